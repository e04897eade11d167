"""The pipelines with the committed weights on bundled scenes: each plan is what its pipeline promises."""

import pytest
import torch
from torchvision.ops import box_iou

from hitlgrasp.data.records import SceneRecords
from hitlgrasp.pipelines.ask import AskPolicy
from hitlgrasp.pipelines.planner import Correction, Planner
from hitlgrasp.pipelines.self_check import SelfCheck
from hitlgrasp.pipelines.simulated_human import SimulatedHuman, target_object
from tiny import SAMPLE_SIM


@pytest.fixture(scope="module")
def planner():
    return Planner()


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("HITLGRASP_CACHE", str(tmp_path / "cache"))


def test_every_pipeline_plans_and_a_correction_reuses_the_image_features(planner):
    record = SceneRecords(SAMPLE_SIM, "test")[0]
    scene = planner.features(record.load_image())
    assert planner.end2end(scene).box is None and planner.end2end(scene).grasps
    graph = planner.scene_graph(scene)
    assert graph.box is not None and len(graph.box) == 4
    own = planner.scene_text(scene, "bert")
    assert own.explanation and 0 <= own.explanation_score <= 1 and own.confidence is not None
    cached = set(scene._cache)
    fixed = planner.intervened(scene, "bert", lambda explanation: Correction("the apple on the left of the cup"))
    assert fixed.corrected and fixed.sentence == "the apple on the left of the cup"
    new = set(scene._cache) - cached
    assert all(key[0] in ("ground", "grasps") for key in new)  # no image encoder ran again
    oracle_box = list(record.scene.objects[0].box)
    oracle = planner.intervened(scene, "bert", lambda explanation: Correction(None, oracle_box), oracle=True)
    assert oracle.box == oracle_box and oracle.pipeline == "SceneText-Interv-Oracle"
    assert planner.ask(scene, lambda e: None, AskPolicy("product", 0.0)).asked is False
    assert planner.ask(scene, lambda e: None, AskPolicy("product", 1.1)).asked is True
    grasp_policy = AskPolicy("grasp", own.top_grasp_score + 0.01)
    asked = planner.ask(scene, lambda e: None, grasp_policy)
    assert asked.asked and asked.confidence == own.top_grasp_score
    with pytest.raises(ValueError):
        AskPolicy("mood", 0.5)


def test_the_simulated_person_corrects_only_wrong_explanations_at_its_rate():
    record = next(r for r in SceneRecords(SAMPLE_SIM, "train") if r.lvmrd.grasp_descriptions())
    right = record.lvmrd.grasp_descriptions()[0].text
    person = SimulatedHuman(record, rate=1.0)
    assert person(right) is None
    correction = person("banana under banana")
    target = target_object(record)
    assert correction is not None and correction.box == list(record.scene.object(target).box)
    assert SimulatedHuman(record, rate=0.0)("banana under banana") is None
    heldout = SimulatedHuman(record, rate=1.0, phrasing="heldout")("banana under banana")
    assert heldout is not None and heldout.text != correction.text
    with pytest.raises(ValueError):
        SimulatedHuman(record, rate=1.5)

def test_grounding_reads_the_detectors_pyramid_once_it_has_run(planner):
    from hitlgrasp.data.transforms import image_tensor

    image = SceneRecords(SAMPLE_SIM, "test")[0].load_image()
    scene = planner.features(image)
    model = planner.parts.grounder("bert").model
    c = model.config
    own = model.image_features(image_tensor(image, c.width, c.height)[None])
    assert planner.parts.grounding_shares_detector("bert")
    scene.regions()
    shared = scene.grounding_features("bert")
    for stride, value in own.items():
        assert shared[stride].shape == value.shape
        top = (slice(None), slice(None), slice(0, value.shape[2] // 4))  # far from the padded bottom edge
        assert torch.allclose(shared[stride][top], value[top], atol=0.02)
    untouched = planner.features(image)  # no detection yet: the model's own encoder, not a detection for it
    assert torch.allclose(untouched.grounding_features("bert")[16], own[16], atol=1e-4)
    assert "regions" not in untouched._cache


def test_the_committed_grounding_chooses_its_box_among_the_explainers_regions(planner):
    from hitlgrasp.pipelines.parts import Parts

    image = SceneRecords(SAMPLE_SIM, "test")[0].load_image()
    scene = planner.features(image)
    assert planner.parts.grounding_reads_regions("bert")
    plan = planner.scene_text(scene, "bert")
    detector = planner.parts.explainer().detector.config
    sx, sy = image.width / detector.width, image.height / detector.height
    region_boxes = [[x1 * sx, y1 * sy, x2 * sx, y2 * sy] for x1, y1, x2, y2 in scene.regions().boxes.tolist()]
    assert plan.box is not None  # this scene's explanation is found
    # a region, or a region voted with the one-stage model's own box (model.region_choice.own_box_weight)
    model = planner.parts.grounder("bert").model
    w = model.config.region_choice.own_box_weight
    own = model.ground_features(scene.grounding_features("bert"), torch.tensor([0]), [plan.sentence])[0].box
    own = [own[0] * image.width / model.config.width, own[1] * image.height / model.config.height,
           own[2] * image.width / model.config.width, own[3] * image.height / model.config.height]
    candidates = region_boxes + [[(1 - w) * r + w * o for r, o in zip(box, own)] for box in region_boxes]
    assert any(max(abs(a - b) for a, b in zip(plan.box, box)) < 1e-2 for box in candidates)
    assert ("region-table", "bert") in scene._cache
    assert not Parts(grounding_regions=False).grounding_reads_regions("bert")


def test_the_graph_signal_reads_the_scene_graphs_graspability_of_the_chosen_object(planner):
    record = SceneRecords(SAMPLE_SIM, "test")[0]
    scene = planner.features(record.load_image())
    nodes = planner.graph_nodes(scene)
    boxes, probs = nodes.boxes, nodes.graspable
    graph = planner.scene_graph(scene)
    best = int(probs.argmax())
    assert graph.box == boxes[best].tolist()
    assert planner.graph_score(scene, graph.box) == pytest.approx(float(probs[best]))
    assert planner.graph_score(scene, None) == 0.0
    assert planner.graph_score(scene, [0.0, 0.0, 1.0, 1.0]) == 0.0  # no node there: nothing vouches for it
    own = planner.scene_text(scene, "bert")
    asked = planner.ask(scene, lambda e: None, AskPolicy("graph", 1.01))
    assert asked.asked and asked.confidence == pytest.approx(planner.graph_score(scene, own.box))
    both = planner.ask(scene, lambda e: None, AskPolicy("grasp_graph", 1.01))
    assert both.confidence == pytest.approx(own.top_grasp_score * planner.graph_score(scene, own.box))
    assert both.covered_score is None  # a signal that does not read it leaves it out
    clear = planner.ask(scene, lambda e: None, AskPolicy("grasp_graph_clear", 1.01))
    covered = planner.covered_score(scene, own.box)
    overlap = box_iou(torch.tensor([own.box]), boxes)[0]
    node = int(overlap.argmax())
    assert overlap[node] >= 0.5  # the graph sees the chosen object: its node's figure is the plan's
    assert covered == pytest.approx(float(planner.graph_nodes(scene).covered[node])) and 0.0 <= covered <= 1.0
    assert clear.confidence == pytest.approx(both.confidence * (1.0 - covered))
    assert planner.covered_score(scene, None) == planner.covered_score(scene, [0.0, 0.0, 1.0, 1.0]) == 0.0


def test_the_asking_robot_averages_the_graspability_of_its_scene_graphs(planner):
    from hitlgrasp.paths import WEIGHTS

    planner = Planner(planner.parts, self_check=SelfCheck())  # the self-check reads graphs of its own
    record = SceneRecords(SAMPLE_SIM, "test")[0]
    scene = planner.features(record.load_image())
    own = planner.scene_text(scene, "bert")
    policy = AskPolicy("graph", 1.01, ("scene_graph", "scene_graph_ask"))
    stems = planner.asking_graphs(policy)
    assert stems == (WEIGHTS / "scene_graph", WEIGHTS / "scene_graph_ask")
    each = [planner.graph_score(scene, own.box, (stem,)) for stem in stems]
    asked = planner.ask(scene, lambda e: None, policy)
    assert asked.asked and asked.confidence == pytest.approx(sum(each) / 2)
    assert planner.graph_score(scene, own.box, (stems[0],)) == planner.graph_score(scene, own.box)  # one file, once
    assert sum(key[0] == "graph-nodes" for key in scene._cache) == 2
    assert planner.asking_graphs(AskPolicy("graph", 0.5)) == (None,)  # no files named: the pipelines' own graph
    with pytest.raises(ValueError):
        AskPolicy("graph", 0.5, "scene_graph")  # a name, not a list of names


def test_the_pipelines_grasp_with_the_flip_their_k_gpn_was_evaluated_with():
    from hitlgrasp.data.transforms import image_tensor
    from hitlgrasp.pipelines.parts import Parts

    image = SceneRecords(SAMPLE_SIM, "test")[0].load_image()
    box = [60.0, 60.0, 140.0, 130.0]
    flipped, plain = Planner(), Planner(Parts(flip_grasps=False))
    assert flipped.parts.grasp_flip(True) and not flipped.parts.grasp_flip(False)  # as the weights' eval says
    model = flipped.parts.grasp_detector(True)
    c = model.config
    x = image_tensor(image, c.width, c.height)[None]
    k = [torch.tensor([box[0] * c.width / image.width, box[1] * c.height / image.height,
                       box[2] * c.width / image.width, box[3] * c.height / image.height])]
    for planner, flip in ((flipped, True), (plain, False)):
        grasps = planner.grasps(planner.features(image), box)
        expected = model.predict(x, k, top=planner.top, flip_test=flip)[0]
        assert len(grasps) == len(expected) > 0
        assert all(abs(a.score - b.score) < 1e-4 for a, b in zip(grasps, expected))


def test_a_planner_first_used_under_inference_mode_plans_there_and_after():
    record = SceneRecords(SAMPLE_SIM, "test")[0]
    fresh = Planner()  # its weights load lazily, here inside the user's inference_mode
    with torch.inference_mode():
        inside = fresh.scene_text(fresh.features(record.load_image()), "bert")
    after = fresh.scene_text(fresh.features(record.load_image()), "bert")
    assert inside.explanation == after.explanation and inside.box == after.box


def test_k_gpn_is_told_the_class_the_detector_gives_the_grounded_box(planner):
    record = SceneRecords(SAMPLE_SIM, "test")[0]
    scene = planner.features(record.load_image())
    regions = scene.regions()
    c = planner.parts.explainer().detector.config
    sx, sy = scene.image.width / c.width, scene.image.height / c.height
    x1, y1, x2, y2 = regions.boxes[0].tolist()
    assert planner.region_class(scene, [x1 * sx, y1 * sy, x2 * sx, y2 * sy]) == int(regions.labels[0])
    assert planner.region_class(scene, [0.0, 0.0, 2.0, 2.0]) is None  # no detection there: "unknown"


def test_the_class_lookup_takes_whole_pixels_on_an_image_of_another_size(planner):
    image = SceneRecords(SAMPLE_SIM, "test")[0].load_image()
    big = image.resize((image.width * 2, image.height * 2))
    scene = planner.features(big)
    regions = scene.regions()
    c = planner.parts.explainer().detector.config
    scale = (big.width / c.width, big.height / c.height) * 2
    box = [round(v * s) for v, s in zip(regions.boxes[0].tolist(), scale)]  # ints, as an annotation holds them
    assert planner.region_class(scene, box) == int(regions.labels[0])


def test_a_relation_check_reads_the_graphs_the_self_check_and_the_asking_robot_read_again(planner, monkeypatch):
    from hitlgrasp.models.captioner.config import RelationCheck
    from hitlgrasp.models.scene_graph import inference

    explainer = planner.parts.explainer()
    graphs = planner.self_check.graphs  # the committed self-check's
    check = RelationCheck(beams=4, threshold=0.6, graphs=graphs, width=320, height=240)
    original = explainer.captioner.config
    explainer.captioner.config = original.model_copy(update={"relation_check": check})
    try:
        record = SceneRecords(SAMPLE_SIM, "test")[1]
        scene = planner.features(record.load_image())
        own = explainer.captions(scene.regions())  # the check's graphs read in the captioner itself
        reads = []
        counted = inference.graspable_nodes
        monkeypatch.setattr("hitlgrasp.pipelines.features.graspable_nodes",
                            lambda *args: reads.append(args[0]) or counted(*args))
        assert [c.text for c in scene.captions()] == [c.text for c in own]
        assert len(reads) == len(graphs)
        planner.ask(scene, lambda e: None, AskPolicy("graph", 0.5, graphs))
        assert len(reads) == len(graphs)  # the self-check and the asking robot found every graph read
        explainer.captioner.config = original.model_copy(update={"relation_check": check,
                                                                 "detector_sha256": "0" * 64})
        with pytest.raises(ValueError, match="another region detector"):
            planner.features(record.load_image()).captions()
    finally:
        explainer.captioner.config = original
