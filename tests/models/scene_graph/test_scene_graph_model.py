import json
import shutil
from pathlib import Path

import pytest
import torch
from click.testing import CliRunner

from hitlgrasp.cli import main
from hitlgrasp.config import ConfigError
from hitlgrasp.data.records import SceneRecords
from hitlgrasp.evaluation.scene_graph_eval import ImageGraph, chosen_is_free, scene_graph_metrics, triple_recall
from hitlgrasp.models.region_detector.model import Regions
from hitlgrasp.models.scene_graph.config import PREDICATES, SceneGraphConfig, SceneGraphRunConfig
from hitlgrasp.models.scene_graph.inference import covered_probability
from hitlgrasp.models.scene_graph.model import GraphOutput, SceneGraphModel, all_pairs
from hitlgrasp.models.scene_graph.registration import training
from hitlgrasp.models.scene_graph.samples import graph_sample, object_boxes
from hitlgrasp.structures.scene import CLASSES
from tiny import SAMPLE_SIM, cli_train


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("HITLGRASP_CACHE", str(tmp_path / "cache"))


def perfect_regions(record, width=320, height=240) -> Regions:
    """The true objects as detections, plus one box that overlaps nothing."""
    boxes = torch.cat([object_boxes(record, width, height), torch.tensor([[0.0, 0.0, 3.0, 3.0]])])
    labels = torch.tensor([CLASSES.index(o.name) for o in record.scene.objects] + [0])
    return Regions(boxes, labels, torch.ones(len(boxes)), torch.randn(len(boxes), 8))


def test_nodes_match_true_objects_and_pairs_carry_the_scene_graph():
    record = next(r for r in SceneRecords(SAMPLE_SIM, "train") if r.lvmrd.graph.on)
    config = SceneGraphConfig(min_score=0.5, max_nodes=30)
    sample = graph_sample(record, perfect_regions(record), 320, 240, config)
    assert sample.matched[:-1].tolist() == [o.index for o in record.scene.objects] and sample.matched[-1] == 0
    free = set(record.lvmrd.collision_free)
    assert sample.graspable.tolist() == [float(o.index in free) for o in record.scene.objects] + [0.0]
    subjects, objects = all_pairs(len(sample.matched))
    predicates = sample.predicates(subjects, objects)
    upper, lower = next(iter(record.lvmrd.graph.on))
    row = {int(i): n for n, i in enumerate(sample.matched.tolist()) if i}
    pair = ((subjects == row[upper]) & (objects == row[lower])).nonzero().item()
    reverse = ((subjects == row[lower]) & (objects == row[upper])).nonzero().item()
    assert PREDICATES[predicates[pair]] == "on" and PREDICATES[predicates[reverse]] == "under"
    assert (predicates[(subjects == len(sample.matched) - 1) | (objects == len(sample.matched) - 1)] == 0).all()


def test_message_passing_gives_one_predicate_per_ordered_pair_and_one_score_per_node():
    torch.manual_seed(0)
    model = SceneGraphModel(SceneGraphConfig(input_dim=10, hidden=16, rgcn_hidden=8, edge_threshold=0.0))
    boxes = torch.tensor([[0.1, 0.1, 0.3, 0.3], [0.2, 0.2, 0.4, 0.5], [0.6, 0.1, 0.9, 0.4]])
    out = model(torch.randn(3, 10), boxes)
    assert out.predicate_logits.shape == (6, len(PREDICATES)) and out.graspable_logits.shape == (3,)
    (out.predicate_logits.sum() + out.graspable_logits.sum()).backward()
    assert model.rgcn[0].weight.grad is not None and model.node_gru.weight_ih.grad.abs().sum() > 0
    single = model(torch.randn(1, 10), boxes[:1])
    assert single.predicate_logits.shape == (0, len(PREDICATES)) and single.graspable_logits.shape == (1,)


def test_a_node_is_covered_by_its_likeliest_edge_saying_another_node_lies_on_it():
    on, under, left = (PREDICATES.index(p) for p in ("on", "under", "left"))
    subjects, objects = all_pairs(3)  # (0,1) (0,2) (1,0) (1,2) (2,0) (2,1)
    logits = torch.full((6, len(PREDICATES)), -20.0)
    logits[:, left] = 20.0
    logits[0, on] = 20.0  # node 0 on node 1, as sure as "left": p(on) = 0.5
    logits[5, under] = 40.0  # node 2 under node 1: something lies on node 2
    out = GraphOutput(subjects, objects, logits, torch.zeros(3))
    covered = covered_probability(out, 3)
    assert covered[1] == pytest.approx(0.5) and covered[2] == pytest.approx(1.0) and covered[0] < 1e-6
    lone = GraphOutput(torch.zeros(0, dtype=torch.long), torch.zeros(0, dtype=torch.long),
                       torch.zeros(0, len(PREDICATES)), torch.zeros(1))
    assert covered_probability(lone, 1).tolist() == [0.0]


def test_recall_counts_true_triples_among_the_best_and_node_accuracy_the_chosen_box():
    boxes = torch.tensor([[0.0, 0.0, 10.0, 10.0], [20.0, 0.0, 30.0, 10.0]])
    subjects, objects = all_pairs(2)
    probabilities = torch.zeros(2, len(PREDICATES))
    probabilities[0, PREDICATES.index("left")] = 0.9  # node 0 left of node 1
    probabilities[1, PREDICATES.index("right")] = 0.8
    graph = ImageGraph(boxes, torch.tensor([0, 1]), torch.ones(2), subjects, objects, probabilities,
                       torch.tensor([0.1, 2.0]), boxes, [(0, "left", 1), (1, "right", 0)], [CLASSES[0], CLASSES[1]],
                       {1})
    assert triple_recall(graph, 20, 0.5) == 1.0 and triple_recall(graph, 1, 0.5) == 0.5
    assert chosen_is_free(graph, 0.5)
    graph.graspable = torch.tensor([2.0, 0.1])
    assert not chosen_is_free(graph, 0.5)
    assert scene_graph_metrics([graph])["node_accuracy"] == 0.0


def test_train_and_eval_scenegraph_from_the_command_line(tmp_path: Path):
    run = tmp_path / "run"
    result = cli_train("scenegraph", {"hidden": 16, "rgcn_hidden": 8}, run, tmp_path)
    assert result.exit_code == 0, result.output
    runner = CliRunner()
    out = tmp_path / "m.json"
    result = runner.invoke(main, ["eval", "scenegraph", "--data", str(SAMPLE_SIM), "--checkpoint", str(run),
                                  "--json", str(out)])
    assert result.exit_code == 0, result.output
    metrics = json.loads(out.read_text())
    assert 0 <= metrics["node_accuracy"] <= 100 and "predicate_recall@20" in metrics


def _with_extra_roots(*roots: Path) -> SceneGraphRunConfig:
    config = SceneGraphRunConfig()
    return config.model_copy(update={"train": config.train.model_copy(update={"extra_roots": tuple(map(str, roots))})})


def test_extra_roots_add_every_image_of_another_root_and_never_the_root_trained_on(tmp_path: Path):
    extra = tmp_path / "extra"
    shutil.copytree(SAMPLE_SIM, extra)
    _, plain = training(SceneGraphRunConfig(), SAMPLE_SIM)
    _, more = training(_with_extra_roots(extra), SAMPLE_SIM)
    assert len(more) == len(plain) + len(SceneRecords(extra, None)) > len(plain)
    with pytest.raises(ConfigError, match="the root trained on"):
        training(_with_extra_roots(SAMPLE_SIM), SAMPLE_SIM)
    with pytest.raises(ConfigError, match="not a directory"):
        training(_with_extra_roots(tmp_path / "missing"), SAMPLE_SIM)
