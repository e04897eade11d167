import pytest
import torch
from pydantic import ValidationError

from hitlgrasp.data.records import SceneRecords
from hitlgrasp.models.captioner.config import RelationCheck
from hitlgrasp.models.captioner.inference import Explainer
from hitlgrasp.models.captioner.model import Caption
from hitlgrasp.models.captioner.relation_check import (
    check_relations,
    graph_models,
    read_graphs,
    relation_support,
)
from hitlgrasp.models.region_detector.model import Regions
from hitlgrasp.models.scene_graph.config import PREDICATES
from hitlgrasp.models.scene_graph.inference import GraphNodes, relation_probability
from hitlgrasp.paths import DEFAULT_CAPTIONER_WEIGHTS
from hitlgrasp.structures.scene import CLASSES
from tiny import SAMPLE_SIM

APPLE, CUP, NOTEBOOK = [10.0, 10.0, 40.0, 40.0], [100.0, 10.0, 140.0, 50.0], [95.0, 30.0, 200.0, 90.0]
SCENE = Regions(torch.tensor([APPLE, CUP, NOTEBOOK]),
                torch.tensor([CLASSES.index(n) for n in ("apple", "cup", "notebook")]),
                torch.tensor([0.9, 0.8, 0.7]), torch.zeros(3, 0))
CHECK = RelationCheck(beams=2, threshold=0.6, graphs=("scene_graph",), width=320, height=240)


def graph(boxes: list[list[float]], edges: dict[tuple[int, int, str], float]) -> GraphNodes:
    """A scene graph's reading with the given pair probabilities (the rest 0)."""
    predicates = torch.zeros(len(boxes), len(boxes), len(PREDICATES))
    for (s, o, relation), p in edges.items():
        predicates[s, o, PREDICATES.index(relation)] = p
    n = len(boxes)
    return GraphNodes(torch.tensor(boxes), torch.ones(n), torch.zeros(n), predicates)


def test_the_relation_is_read_from_the_pair_of_nodes_at_the_two_boxes():
    nodes = graph([CUP, APPLE, [300, 200, 310, 210]], {(1, 0, "left"): 0.8, (0, 1, "right"): 0.7})
    assert relation_probability(nodes, APPLE, CUP, "left") == pytest.approx(0.8)
    assert relation_probability(nodes, CUP, APPLE, "right") == pytest.approx(0.7)
    assert relation_probability(nodes, APPLE, CUP, "right") == 0.0
    assert relation_probability(nodes, NOTEBOOK, CUP, "on") == 0.0  # no node at the notebook
    assert relation_probability(nodes, APPLE, APPLE, "left") == 0.0  # one node is not a pair
    assert relation_probability(graph([APPLE], {}), APPLE, CUP, "left") == 0.0


def test_support_averages_the_graphs_over_the_pairs_the_regions_bear_out():
    sure = graph([APPLE, CUP, NOTEBOOK], {(0, 1, "left"): 0.9, (1, 2, "on"): 0.2})
    blind = graph([NOTEBOOK], {})  # sees neither the apple nor the cup
    assert relation_support("apple on the left of cup", SCENE, [sure], 0.3) == pytest.approx(0.9)
    assert relation_support("apple on the left of cup", SCENE, [sure, blind], 0.3) == pytest.approx(0.45)
    assert relation_support("cup on notebook", SCENE, [sure], 0.3) == pytest.approx(0.2)
    assert relation_support("apple on the right of cup", SCENE, [sure], 0.3) == 0.0  # the boxes bear it out nowhere
    assert relation_support("apple apple", SCENE, [sure], 0.3) == 0.0


def test_the_first_of_the_best_explanations_whose_relation_the_graphs_bear_out_is_said_first():
    nodes = [graph([APPLE, CUP, NOTEBOOK], {(0, 1, "left"): 0.9, (1, 2, "on"): 0.3})]
    beams = [Caption("cup on notebook", -0.5), Caption("apple on the left of cup", -0.7), Caption("tape on cup", -0.9)]
    assert check_relations(beams, SCENE, nodes, CHECK, 0.3) == [beams[1], beams[0], beams[2]]
    assert check_relations(beams, SCENE, nodes, CHECK.model_copy(update={"beams": 1}), 0.3) == beams
    assert check_relations(beams, SCENE, nodes, CHECK.model_copy(update={"threshold": 0.95}), 0.3) == beams


def test_a_relation_check_names_its_graphs_and_a_probability():
    for bad in ({"graphs": ()}, {"graphs": ("",)}, {"threshold": 1.5}, {"beams": 0}):
        with pytest.raises(ValidationError):
            RelationCheck(**(CHECK.model_dump() | bad))


@pytest.fixture(scope="module")
def explainer():
    return Explainer.load(DEFAULT_CAPTIONER_WEIGHTS)


def test_graph_files_must_be_scene_graphs_of_the_captioners_detector(explainer):
    sha = explainer.captioner.config.detector_sha256
    assert len(graph_models(CHECK, sha)) == 1
    with pytest.raises(ValueError, match="another region detector"):
        graph_models(CHECK, "0" * 64)
    with pytest.raises(ValueError, match="scene graph cannot be read"):
        graph_models(CHECK.model_copy(update={"graphs": ("no_such_graph",)}), sha)
    with pytest.raises(ValueError, match="not a scene graph"):
        graph_models(CHECK.model_copy(update={"graphs": ("grasp_kgpn",)}), sha)


def test_with_the_committed_parts_the_check_only_reorders_the_beams(explainer):
    plain = explainer.captioner.config.model_copy(update={"relation_check": None})
    check = RelationCheck(beams=4, threshold=0.6, graphs=("scene_graph", "scene_graph_ask"), width=320, height=240)
    checked = plain.model_copy(update={"relation_check": check})
    models = graph_models(check, plain.detector_sha256)
    original = explainer.captioner.config
    try:
        for record in list(SceneRecords(SAMPLE_SIM, "test"))[:4]:
            regions = explainer.regions(record.load_image())
            explainer.captioner.config = plain
            before = explainer.captions(regions)
            explainer.captioner.config = checked
            after = explainer.captions(regions)
            assert sorted(b.text for b in after) == sorted(b.text for b in before)
            support = [relation_support(b.text, regions, read_graphs(check, models, regions), 0.3) for b in before[:4]]
            passed = [k for k, s in enumerate(support) if s >= 0.6]
            assert after[0].text == before[passed[0] if passed else 0].text
    finally:
        explainer.captioner.config = original


def test_a_captioner_exported_with_the_check_says_its_checked_explanations(explainer, tmp_path, monkeypatch):
    import json

    from click.testing import CliRunner

    from hitlgrasp.cli import main

    monkeypatch.setenv("HITLGRASP_CACHE", str(tmp_path / "cache"))
    check = RelationCheck(beams=4, threshold=0.6, graphs=("scene_graph",), width=320, height=240)
    out, predictions = tmp_path / "captioner", tmp_path / "said.jsonl"
    setting = f"model.relation_check={json.dumps(check.model_dump(mode='json'))}"
    result = CliRunner().invoke(main, ["export", str(DEFAULT_CAPTIONER_WEIGHTS), "--out", str(out), "--set", setting])
    assert result.exit_code == 0, result.output
    result = CliRunner().invoke(main, ["eval", "captioner", "--data", str(SAMPLE_SIM), "--split", "test",
                                       "--checkpoint", str(out), "--predictions", str(predictions)])
    assert result.exit_code == 0, result.output
    said = {row["image_id"]: row["text"] for row in map(json.loads, predictions.read_text().splitlines())}
    original = explainer.captioner.config
    explainer.captioner.config = original.model_copy(update={"relation_check": check})
    try:
        for record in SceneRecords(SAMPLE_SIM, "test"):
            assert said[record.image_id] == explainer.captions(explainer.regions(record.load_image()))[0].text
    finally:
        explainer.captioner.config = original
