import torch

from hitlgrasp.data.grasp_dataset import GraspDataset
from hitlgrasp.models.grasp_detector import training
from hitlgrasp.models.grasp_detector.training import GraspTask
from tiny import SAMPLE_SIM, tiny_run


def test_colour_jitter_changes_training_images_and_keeps_them_in_range():
    assert GraspTask(tiny_run(), None).jitter is None
    task = GraspTask(tiny_run(train={"colour_jitter": 0.4}), None)
    image = GraspDataset(SAMPLE_SIM, None, 96, 72)[0].image
    torch.manual_seed(0)
    changed = task.jitter(image)
    assert changed.shape == image.shape and not torch.equal(changed, image)
    assert changed.min() >= 0 and changed.max() <= 1


def test_validation_scores_as_many_images_as_configured(monkeypatch):
    seen = []

    def count(model, samples, mode, batch_size=8, any_free=False, flip_test=False):
        seen.append(len(list(samples)))
        return {"R@1": 0.0, "R@5": 0.0, "P@1": 0.0}

    monkeypatch.setattr(training, "evaluate_grasps", count)
    data = GraspDataset(SAMPLE_SIM, None, 96, 72)
    for config in (tiny_run(train={"validation_images": 3}), tiny_run(train={"validation_images": None})):
        task = GraspTask(config, data)
        task.validate(task.build_model())
    assert seen == [3, len(data)]
