"""The robot's self-check: its setting file, and the rule by which it says another explanation."""

import json
from dataclasses import dataclass

import pytest

from hitlgrasp.models.captioner.model import Caption
from hitlgrasp.pipelines.parts import Parts
from hitlgrasp.pipelines.planner import Plan, Planner
from hitlgrasp.pipelines.self_check import SELF_CHECK_CONFIG, SelfCheck, SelfCheckConfigError, load_self_check


def test_the_setting_file_is_read_strictly_and_its_absence_means_no_check(tmp_path):
    path = tmp_path / "self_check.json"
    assert not load_self_check(path).on  # no file: the robot says its first explanation
    path.write_text(json.dumps({"beams": 3, "threshold": 0.9, "graphs": ["scene_graph"]}))
    assert load_self_check(path) == SelfCheck(3, 0.9, ("scene_graph",))
    for bad in ("{", "[]", '{"threshold": 0.9}', '{"beams": 0, "threshold": 0.9}', '{"beams": 2.5, "threshold": 0.9}',
                '{"beams": 2, "threshold": 1.5}', '{"beams": 2, "threshold": 0.9, "graphs": "scene_graph"}'):
        path.write_text(bad)
        with pytest.raises(SelfCheckConfigError, match=str(path)):
            load_self_check(path)


def test_the_committed_self_check_is_on_and_names_scene_graph_files_that_load():
    from hitlgrasp.paths import WEIGHTS
    from hitlgrasp.registry import load

    check = load_self_check()
    assert SELF_CHECK_CONFIG.exists() and check.on
    for name in check.graphs:
        assert load(WEIGHTS / name).spec.name == "scenegraph"


@dataclass
class Scene:
    """What scene_text reads of a scene: the captioner's beams in the robot's order."""

    beams: list[str]

    def captions(self) -> list[Caption]:
        return [Caption(text, -1.0 - k) for k, text in enumerate(self.beams)]


class StubPlanner(Planner):
    """Grounds each sentence to a box of its own and rates it by a table, so that only the rule is tested."""

    def __init__(self, graspable: dict[str, float], check: SelfCheck):
        super().__init__(Parts(), self_check=check)
        self.graspable, self.grounded = graspable, []
        self.boxes = {text: [float(k), 0.0, k + 1.0, 1.0] for k, text in enumerate(graspable)}

    def replan(self, scene, text: str, encoder: str = "bert", name: str = "re-plan") -> Plan:
        self.grounded.append(text)
        return Plan(name, [], box=self.boxes[text], sentence=text, grounding_score=0.9)

    def graph_score(self, scene, box, stems=(None,)) -> float:
        return next(g for text, g in self.graspable.items() if self.boxes[text] == box)


CHECK = SelfCheck(beams=2, threshold=0.9)


@pytest.mark.parametrize("graspable, said", [
    ({"a": 0.95, "b": 0.99}, "a"),  # the first is graspable enough: said, the next never grounded
    ({"a": 0.50, "b": 0.92}, "b"),  # the first is not, the next is
    ({"a": 0.50, "b": 0.70}, "b"),  # neither: the more graspable
    ({"a": 0.70, "b": 0.50}, "a"),
    ({"a": 0.10, "b": 0.20, "c": 0.99}, "b"),  # only the two best are weighed
])
def test_the_robot_says_the_first_of_its_best_explanations_whose_object_is_graspable(graspable, said):
    planner = StubPlanner(graspable, CHECK)
    plan = planner.scene_text(Scene(list(graspable)), "bert")
    assert plan.explanation == plan.sentence == said and plan.box == planner.boxes[said]
    assert plan.graph_score == graspable[said]
    assert plan.dropped_explanation == (None if said == "a" else "a")
    assert planner.grounded == (["a"] if graspable["a"] >= CHECK.threshold else ["a", "b"])
    assert plan.explanation_score == pytest.approx(Scene(list(graspable)).captions()[list(graspable).index(said)].score)


def test_without_the_check_the_robot_says_its_first_explanation_and_asks_no_graph():
    planner = StubPlanner({"a": 0.1, "b": 0.99}, SelfCheck())
    plan = planner.scene_text(Scene(["a", "b"]), "bert")
    assert plan.explanation == "a" and plan.dropped_explanation is None and plan.graph_score is None
    assert planner.grounded == ["a"]
