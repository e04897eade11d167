import json
from pathlib import Path

import pytest
import torch
from click.testing import CliRunner

from hitlgrasp.cli import main
from hitlgrasp.data.records import SceneRecords
from hitlgrasp.models.occlusion.config import OUTCOMES, OcclusionConfig, OcclusionRunConfig
from hitlgrasp.models.occlusion.model import (
    OcclusionNet,
    box_masks,
    on_probabilities,
    overlap_likeness,
    owner_targets,
    touching_pairs,
)
from hitlgrasp.models.occlusion.samples import pair_sample, truth_sample
from hitlgrasp.models.occlusion.training import OcclusionTask, jittered, rank_auc
from hitlgrasp.models.region_detector.model import Regions
from hitlgrasp.models.scene_graph.samples import object_boxes
from hitlgrasp.structures.scene import CLASSES
from tiny import SAMPLE_SIM, cli_train

TINY = {"channels": (4, 8), "hidden": 8, "size": 16}


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("HITLGRASP_CACHE", str(tmp_path / "cache"))


def test_only_boxes_that_touch_make_pairs_each_once():
    boxes = torch.tensor([[0.0, 0.0, 10.0, 10.0], [11.0, 0.0, 20.0, 10.0], [50.0, 50.0, 60.0, 60.0]])
    assert touching_pairs(boxes, touch=2.0).tolist() == [[0, 1]]
    assert touching_pairs(boxes, touch=0.0).tolist() == []
    assert touching_pairs(boxes[:1], touch=2.0).shape == (0, 2)


def test_a_box_mask_marks_the_crop_cells_inside_the_box():
    square = torch.tensor([[0.0, 0.0, 8.0, 8.0]])
    mask = box_masks(square, torch.tensor([[0.0, 0.0, 4.0, 8.0]]), 4)[0]
    assert mask[:, :2].eq(1).all() and mask[:, 2:].eq(0).all()


def test_pairs_carry_who_lies_on_whom_from_the_scene_graph():
    record = next(r for r in SceneRecords(SAMPLE_SIM, "train") if r.lvmrd.graph.on)
    boxes = object_boxes(record, 320, 240)
    labels = torch.tensor([CLASSES.index(o.name) for o in record.scene.objects])
    regions = Regions(boxes, labels, torch.ones(len(boxes)), torch.zeros(len(boxes), 4))
    sample = pair_sample(record, regions, 320, 240, OcclusionConfig(min_score=0.5, max_nodes=30))
    index = sample.matched.tolist()
    on = record.lvmrd.graph.on
    for (i, j), label in zip(sample.pairs.tolist(), sample.labels.tolist()):
        a, b = index[i], index[j]
        expected = "first on second" if (a, b) in on else "second on first" if (b, a) in on else "neither"
        assert OUTCOMES[label] == expected
    assert sample.labels.gt(0).any()
    free = set(record.lvmrd.collision_free)
    assert sample.covered.tolist() == [i not in free for i in index]
    truth = truth_sample(record, 320, 240, OcclusionConfig())
    assert truth.matched.tolist() == [o.index for o in record.scene.objects]
    assert torch.equal(truth.pairs, sample.pairs) and torch.equal(truth.labels, sample.labels)


def test_the_reader_gives_each_ordered_pair_a_probability_the_same_either_way_round():
    torch.manual_seed(0)
    model = OcclusionNet(OcclusionConfig(**TINY)).eval()
    image = torch.rand(3, 60, 80)
    boxes = torch.tensor([[10.0, 10.0, 40.0, 40.0], [30.0, 20.0, 60.0, 50.0], [70.0, 0.0, 79.0, 9.0]])
    on = on_probabilities(model, image, boxes)
    assert on.shape == (3, 3) and on[2].eq(0).all() and on[:, 2].eq(0).all() and on.diagonal().eq(0).all()
    assert 0 < float(on[0, 1] + on[1, 0]) <= 1
    swapped = on_probabilities(model, image, boxes[[1, 0, 2]])
    assert swapped[1, 0] == pytest.approx(float(on[0, 1]), abs=1e-5)
    reading = OcclusionNet(OcclusionConfig(**TINY))(image[None], [boxes], [torch.tensor([[0, 1]])])
    reading.logits.sum().backward()


def test_owner_targets_name_the_object_each_cell_shows():
    segmentation = torch.zeros(8, 8, dtype=torch.long)
    segmentation[:, :4] = 3
    segmentation[:, 4:] = 5
    squares = torch.tensor([[0.0, 0.0, 8.0, 8.0], [-8.0, 0.0, 8.0, 16.0]])
    targets = owner_targets(segmentation, squares, torch.tensor([3, 5]), torch.tensor([5, 7]), 2)
    assert targets[0].tolist() == [[1, 2], [1, 2]]  # the first object left, the second right
    assert targets[1].tolist() == [[0, 1], [0, 0]]  # cells off the image show nothing; object 5 is the first here
    first_box, second_box = torch.tensor([[0.0, 0.0, 6.0, 8.0]]), torch.tensor([[2.0, 0.0, 8.0, 8.0]])
    first, second = overlap_likeness(torch.ones(1, 3, 4, 4), box_masks(squares[:1], first_box, 4),
                                     box_masks(squares[:1], second_box, 4), torch.tensor(1.0))
    assert float(first) == pytest.approx(0.5) and float(second) == pytest.approx(0.5)


def test_a_reader_of_depth_needs_a_depth_map_and_trains_on_the_true_boxes_and_their_masks():
    torch.manual_seed(0)
    record = next(r for r in SceneRecords(SAMPLE_SIM, "train") if r.lvmrd.graph.on)
    image, boxes = torch.rand(3, 240, 320), object_boxes(record, 320, 240)
    reader = OcclusionNet(OcclusionConfig(**TINY, depth=True)).eval()
    with pytest.raises(ValueError, match="depth map"):
        on_probabilities(reader, image, boxes)
    on = on_probabilities(reader, image, boxes, torch.full((1, 240, 320), 500.0))
    assert on.shape == (len(boxes), len(boxes))
    for depth in (False, True):
        config = OcclusionRunConfig(model=OcclusionConfig(**TINY, depth=depth))
        task = OcclusionTask(config, [])
        model = task.build_model().train()
        sample = truth_sample(record, 320, 240, config.model)
        losses = task.batch_loss(model, [sample], torch.Generator().manual_seed(0))
        assert set(losses) == {"loss_on", "loss_owner"} and all(float(v.detach()) > 0 for v in losses.values())
        sum(losses.values()).backward()
        assert model.owner.weight.grad.abs().sum() > 0


def test_rank_auc_and_jitter():
    assert rank_auc(torch.tensor([0.9, 0.8, 0.1]), torch.tensor([True, True, False])) == 1.0
    assert rank_auc(torch.tensor([0.5, 0.5]), torch.tensor([True, False])) == 0.5
    assert rank_auc(torch.tensor([0.5]), torch.tensor([True])) == 0.5
    boxes = torch.tensor([[0.0, 0.0, 10.0, 10.0]])
    assert torch.equal(jittered(boxes, 0.0, torch.Generator().manual_seed(0)), boxes)


def test_train_and_eval_occlusion_from_the_command_line(tmp_path: Path):
    run = tmp_path / "run"
    result = cli_train("occlusion", TINY | {"depth": True}, run, tmp_path)
    assert result.exit_code == 0, result.output
    out = tmp_path / "m.json"
    result = CliRunner().invoke(main, ["eval", "occlusion", "--data", str(SAMPLE_SIM), "--checkpoint", str(run),
                                       "--json", str(out)])
    assert result.exit_code == 0, result.output
    metrics = json.loads(out.read_text())
    assert 0 <= metrics["covered_auc"] <= 100 and 0 <= metrics["pair_accuracy"] <= 100
    no_weights = CliRunner().invoke(main, ["eval", "occlusion", "--data", str(SAMPLE_SIM)])
    assert no_weights.exit_code != 0 and "pass --checkpoint" in no_weights.output
