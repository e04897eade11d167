from pathlib import Path

import pytest
import torch

from hitlgrasp.data.grasp_dataset import GraspDataset
from hitlgrasp.models.grasp_detector import GraspDetector
from hitlgrasp.models.grasp_detector.config import GraspDetectorConfig, GraspTrainSettings
from hitlgrasp.models.grasp_detector.object_context import ObjectContext, position_in_box
from hitlgrasp.models.grasp_detector.training import GraspTask, choose_k, with_k
from hitlgrasp.structures.scene import CLASSES
from tiny import SAMPLE_SIM, tiny_config, tiny_kgpn_step, tiny_run


def test_position_in_box_is_in_k_frame():
    k = torch.tensor([10.0, 20.0, 50.0, 40.0])
    boxes = torch.tensor([[25.0, 25.0, 35.0, 35.0], [0.0, 0.0, 400.0, 400.0]])
    out = position_in_box(boxes, k)
    assert out[0].tolist() == pytest.approx([0.5, 0.5, 0.25, 0.5])
    assert out[1].max() <= 2.0 and out[1].min() >= -1.0  # far outside k: clamped


def test_object_context_depends_on_k_and_zeroes_without_it():
    torch.manual_seed(0)
    context = ObjectContext(in_channels=8, roi_size=4, region_dim=16, dim=12, stride=8).eval()
    fmap = torch.rand(2, 8, 9, 12)
    regions = torch.rand(6, 16)
    boxes = [torch.tensor([[8.0, 8.0, 20.0, 16.0]] * 3), torch.tensor([[30.0, 20.0, 40.0, 30.0]] * 3)]
    a = context(fmap, regions, boxes, [torch.tensor([0.0, 0.0, 40.0, 30.0]), None])
    b = context(fmap, regions, boxes, [torch.tensor([40.0, 30.0, 90.0, 70.0]), None])
    assert a.shape == (6, 16)
    assert not torch.allclose(a[:3], b[:3])  # the first image's k changed
    assert torch.allclose(a[3:], b[3:])  # the second has none either time


def test_kgpn_with_object_context_trains_and_predicts():
    model, sample = tiny_kgpn_step(object_context=8)
    assert all(p.grad is not None for p in model.roi_head.object_context.parameters())
    assert model.eval().predict(sample.image[None], [sample.object_boxes[0]], top=3)[0]


def test_deeper_mixing_trains_every_layer():
    model, sample = tiny_kgpn_step(object_context=8, context_layers=2)
    linears = [m for m in model.roi_head.object_context.mix if isinstance(m, torch.nn.Linear)]
    assert len(linears) == 2
    assert all(layer.weight.grad.abs().sum() > 0 for layer in linears)
    assert model.eval().predict(sample.image[None], [sample.object_boxes[0]], top=3)[0]


def test_the_class_input_without_an_object_context_is_refused():
    with pytest.raises(ValueError, match="class_input needs"):
        GraspDetectorConfig(class_input=True)


def test_context_layers_below_one_is_refused():
    with pytest.raises(ValueError, match="context_layers"):
        GraspDetectorConfig(context_layers=0)


def test_object_class_loss_trains_a_classifier_on_k_embedding():
    torch.manual_seed(0)
    cfg = tiny_run(model=dict(object_context=8, object_class_loss=0.5))
    samples = [GraspDataset(SAMPLE_SIM, None, cfg.model.width, cfg.model.height)[i] for i in range(2)]
    task = GraspTask(cfg, None)
    model = task.build_model()
    losses = task.batch_loss(model, samples, torch.Generator().manual_seed(0))
    assert losses["loss_object_class"] > 0
    sum(losses.values()).backward()
    assert model.roi_head.object_context.classify.weight.grad.abs().sum() > 0


def test_with_k_names_the_class_of_the_chosen_object():
    sample = GraspDataset(SAMPLE_SIM, None, 96, 72)[0]
    position = sample.positions_with_grasps()[0]
    targets, k = with_k(sample, position)
    assert torch.equal(k, sample.object_boxes[position])
    assert CLASSES[int(targets["k_class"])] == sample.scene.object(int(sample.object_index[position])).name
    assert with_k(sample, None) == (sample.targets, None)


def test_without_the_class_loss_there_is_no_classifier():
    """Weights trained before the option existed still load: no extra layer."""
    model = GraspDetector(tiny_config(object_context=8))
    assert model.roi_head.object_context.classify is None
    assert not any("classify" in name for name in model.state_dict())


def test_end2end_ignores_object_context():
    assert GraspDetector(tiny_config(use_k=False, object_context=8)).roi_head.object_context is None


def test_train_k_any_also_draws_objects_that_are_not_free():
    sample = GraspDataset(SAMPLE_SIM, None, 96, 72)[0]
    with_grasps = sample.positions_with_grasps()
    sample.collision_free[:] = False
    sample.collision_free[with_grasps[0]] = True
    gen = torch.Generator().manual_seed(0)
    free_draws = {choose_k(sample, gen, "free") for _ in range(20)}
    any_draws = {choose_k(sample, gen, "any") for _ in range(40)}
    assert free_draws == {with_grasps[0]}
    assert any_draws == set(with_grasps) and len(any_draws) > 1


def test_train_k_rejects_unknown_policy():
    with pytest.raises(ValueError, match="train_k"):
        GraspTrainSettings(train_k="random")


def test_the_class_input_starts_at_zero_so_a_file_without_it_predicts_the_same(tmp_path: Path):
    from hitlgrasp.engine.checkpoint import CheckpointError, load_checkpoint, save_checkpoint

    torch.manual_seed(0)
    before = GraspDetector(tiny_config(object_context=8)).eval()
    with_class = GraspDetector(tiny_config(object_context=8, class_input=True)).eval()
    stem = tmp_path / "before"
    save_checkpoint(stem, before, {"task": "grasp"})
    with pytest.raises(CheckpointError, match="missing"):
        load_checkpoint(stem, with_class)
    load_checkpoint(stem, with_class, may_lack=frozenset(with_class.added_keys()))
    sample = GraspDataset(SAMPLE_SIM, None, 96, 72)[0]
    k = [sample.object_boxes[0]]
    first = before.predict(sample.image[None], k, top=3)[0]
    assert with_class.predict(sample.image[None], k, top=3, k_classes=[3])[0] == first
    with torch.no_grad():
        with_class.roi_head.object_context.class_embedding.weight[3].normal_()
    assert with_class.predict(sample.image[None], k, top=3, k_classes=[None])[0] == first  # "unknown" is untouched
    assert with_class.predict(sample.image[None], k, top=3, k_classes=[3])[0] != first


def test_class_input_training_withholds_the_class_from_a_share_of_images():
    from hitlgrasp.models.grasp_detector.object_context import UNKNOWN_CLASS

    cfg = tiny_run(model=dict(object_context=8, class_input=True), train=dict(class_dropout=0.5))
    task = GraspTask(cfg, None)
    sample = GraspDataset(SAMPLE_SIM, None, 96, 72)[0]
    generator = torch.Generator().manual_seed(0)
    given = [int(task._with_k(sample, generator)[0]["k_class_input"]) for _ in range(40)]
    assert 5 < given.count(UNKNOWN_CLASS) < 35 and any(c != UNKNOWN_CLASS for c in given)
    losses = task.batch_loss(task.build_model(), [sample], torch.Generator().manual_seed(0))
    sum(losses.values()).backward()
