import shutil

import pytest
import torch

from hitlgrasp.config import ConfigError
from hitlgrasp.data.grasp_dataset import GraspDataset
from hitlgrasp.data.records import SceneRecords
from hitlgrasp.models.grasp_detector import training
from hitlgrasp.models.grasp_detector.registration import training as grasp_training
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


def test_k_from_regions_hands_the_detectors_box_and_keeps_the_labelled_one_for_algorithm_1():
    data = GraspDataset(SAMPLE_SIM, None, 96, 72, flip=True)
    sample = next(data[i] for i in range(len(data)) if data[i].flipped and data[i].free_positions_with_grasps())
    near = {(sample.image_id, True): sample.object_boxes + torch.tensor([1.0, -1.0, 1.0, 1.0])}
    generator = torch.Generator().manual_seed(0)
    plain = GraspTask(tiny_run(), None, near)  # share 0: the labelled box, whatever the regions
    targets, k = plain._with_k(sample, generator)
    assert "k_truth" not in targets and any(torch.equal(k, b) for b in sample.object_boxes)
    task = GraspTask(tiny_run(train={"k_from_regions": 1.0}), None, near)
    targets, k = task._with_k(sample, generator)
    truth = targets["k_truth"]
    assert any(torch.equal(truth, b) for b in sample.object_boxes)
    assert torch.allclose(k, truth + torch.tensor([1.0, -1.0, 1.0, 1.0]))
    far = {(sample.image_id, True): torch.tensor([[0.0, 0.0, 2.0, 2.0]])}  # no region overlaps: labelled box
    targets, k = GraspTask(tiny_run(train={"k_from_regions": 1.0}), None, far)._with_k(sample, generator)
    assert "k_truth" not in targets
    losses = task.batch_loss(task.build_model(), [sample], generator)
    assert all(torch.isfinite(v) for v in losses.values())


def test_detected_box_is_the_best_overlap_above_the_bar():
    k = torch.tensor([10.0, 10.0, 30.0, 30.0])
    regions = torch.tensor([[0.0, 0.0, 5.0, 5.0], [11.0, 10.0, 31.0, 30.0], [10.0, 10.0, 20.0, 30.0]])
    assert torch.equal(training.detected_box(regions, k), regions[1])
    assert training.detected_box(regions[:1], k) is None and training.detected_box(None, k) is None


def test_extra_roots_add_every_image_and_its_mirror(tmp_path):
    extra = tmp_path / "other_seed"
    shutil.copytree(SAMPLE_SIM, extra)
    _, alone = grasp_training(tiny_run(), SAMPLE_SIM)
    _, more = grasp_training(tiny_run(train={"extra_roots": (str(extra),)}), SAMPLE_SIM)
    assert len(more) == len(alone) + 2 * len(SceneRecords(extra, None))
    assert more[len(alone)].image_id == SceneRecords(extra, None)[0].image_id
    assert more[len(more) - 1].flipped
    for root, message in ((SAMPLE_SIM, "unseen"), (tmp_path / "nowhere", "not a directory")):
        with pytest.raises(ConfigError, match=message):
            grasp_training(tiny_run(train={"extra_roots": (str(root),)}), SAMPLE_SIM)
    with pytest.raises(ConfigError, match="k_from_regions"):
        grasp_training(tiny_run(train={"extra_roots": (str(extra),), "k_from_regions": 0.5}), SAMPLE_SIM)
