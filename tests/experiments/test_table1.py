"""``hitlgrasp experiment table1`` and ``intervention-curve`` on two bundled scenes, committed weights."""

import json
from pathlib import Path

from click.testing import CliRunner

from hitlgrasp.cli import main
from hitlgrasp.commands.experiment import default_ask_policy
from hitlgrasp.experiments.table1 import (
    ROWS,
    SceneOutcome,
    ask_curve,
    curve_of,
    hits_at_1,
    operating_point,
    policy_curves,
)
from hitlgrasp.models.grasp_detector.model import GraspPrediction
from hitlgrasp.pipelines.ask import SIGNALS
from hitlgrasp.pipelines.planner import Plan
from hitlgrasp.pipelines.self_check import load_self_check
from hitlgrasp.structures.grasp import Grasp
from tiny import SAMPLE_SIM


def test_table1_writes_every_row_and_refuses_to_overwrite(tmp_path: Path, monkeypatch):
    monkeypatch.setenv("HITLGRASP_CACHE", str(tmp_path / "cache"))
    out = tmp_path / "t1"
    args = ["experiment", "table1", "--data", str(SAMPLE_SIM), "--split", "val", "--out", str(out), "--quiet"]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    table = json.loads((out / "table1.json").read_text())
    assert set(table["rows"]) == set(ROWS) and table["protocol"] == "any-free"
    assert {"R@1", "P@10", "chosen_free_percent", "R@1_stacks"} <= set(table["rows"]["End2End"])
    assert "asked_percent" in table["rows"]["SceneText-Ask-BERT"]
    assert (out / "table1.md").read_text().count("| SceneText") == 8
    assert "A perfect asker reaches" in (out / "table1.md").read_text()
    assert (out / "ask_curve.png").read_bytes()[:4] == b"\x89PNG"
    assert set(table["ask_policy_curves"]) == {"committed signal", "perfect asker"}
    ask = json.loads((out / "ask.json").read_text())
    assert {"signal", "threshold"} <= set(ask) and set(table["ask_operating_points"]) == set(SIGNALS)
    assert all(0.0 <= s["covered_score"] <= 1.0 for s in table["scenes_detail"])  # for every signal, offline
    assert ask["graphs"] == table["ask_policy"]["graphs"] == list(default_ask_policy().graphs)
    check = load_self_check()
    assert table["self_check"] == {"beams": check.beams, "threshold": check.threshold, "graphs": list(check.graphs)}
    again = CliRunner().invoke(main, args)
    assert again.exit_code == 1 and "--force" in again.output


def test_table1_without_the_self_check_and_with_a_malformed_one(tmp_path: Path, monkeypatch):
    import hitlgrasp.pipelines.self_check as self_check

    monkeypatch.setenv("HITLGRASP_CACHE", str(tmp_path / "cache"))
    args = ["experiment", "table1", "--data", str(SAMPLE_SIM), "--split", "test", "--limit", "1", "--quiet"]
    result = CliRunner().invoke(main, args + ["--out", str(tmp_path / "plain"), "--no-self-check"])
    assert result.exit_code == 0, result.output
    assert json.loads((tmp_path / "plain" / "table1.json").read_text())["self_check"]["beams"] == 1
    config = tmp_path / "self_check.json"
    config.write_text('{"beams": 2}')
    monkeypatch.setattr(self_check, "SELF_CHECK_CONFIG", config)
    result = CliRunner().invoke(main, args + ["--out", str(tmp_path / "bad")])
    assert result.exit_code == 1 and str(config) in result.output and "not a self-check" in result.output
    assert not (tmp_path / "bad" / "table1.json").exists()


def test_intervention_curve_writes_table_json_and_plot(tmp_path: Path, monkeypatch):
    monkeypatch.setenv("HITLGRASP_CACHE", str(tmp_path / "cache"))
    out = tmp_path / "curve"
    result = CliRunner().invoke(main, ["experiment", "intervention-curve", "--data", str(SAMPLE_SIM), "--split",
                                       "val", "--out", str(out), "--quiet"])
    assert result.exit_code == 0, result.output
    curve = json.loads((out / "intervention_curve.json").read_text())
    assert [r["rate"] for r in curve["rows"]] == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert curve["rows"][0]["SceneText-BERT"] == curve["rows"][0]["SceneText-Interv-BERT"]
    assert (out / "intervention_curve.png").read_bytes()[:4] == b"\x89PNG"


def outcome(confidence: float, own_right: bool, fixed_right: bool) -> SceneOutcome:
    truth = Grasp(50, 50, 0, 20, 10)
    miss = Grasp(200, 150, 90, 20, 10)

    def plan(name: str, right: bool, conf: float = 1.0) -> Plan:
        return Plan(name, [GraspPrediction(truth if right else miss, conf, conf, conf)], explanation_score=1.0,
                    grounding_score=1.0)

    return SceneOutcome("x", {"SceneText-BERT": plan("SceneText-BERT", own_right, confidence),
                              "SceneText-Interv-BERT": plan("SceneText-Interv-BERT", fixed_right)},
                        [truth], [], [], False)


def test_the_asking_robot_asks_the_least_confident_first_and_stops_when_close_enough():
    scenes = [outcome(0.1, False, True), outcome(0.9, True, True), outcome(0.2, False, False),
              outcome(0.8, True, True)]
    curve = ask_curve(scenes, "grasp", steps=4)
    assert ask_curve(scenes, "product", steps=4) == curve  # the other factors are 1 here
    assert [p["R@1"] for p in curve] == [50.0, 75.0, 75.0, 75.0, 75.0]
    assert curve[1]["asked_percent"] == 25.0 and 0.1 <= curve[1]["threshold"] < 0.2
    point = operating_point(curve, full=75.0)
    assert point["asked_percent"] == 25.0
    assert operating_point(curve, full=90.0)["asked_percent"] == 100.0
    pooled = curve_of([0.1, 0.9, 0.2, 0.8], [False, True, False, True], [True, True, False, True], steps=4)
    assert pooled == curve  # from each scene's numbers alone, as several runs' scenes are pooled


def test_a_malformed_asking_point_is_an_error_naming_the_file_not_a_robot_that_never_asks(tmp_path: Path,
                                                                                          monkeypatch):
    import hitlgrasp.commands.experiment as experiment

    config = tmp_path / "ask.json"
    monkeypatch.setattr(experiment, "ASK_CONFIG", config)
    assert experiment.default_ask_policy().threshold == 0.0  # no file: never asking
    for bad in ("{", '{"signal": "graph"}', '{"signal": "mood", "threshold": 0.5}',
                '{"signal": "graph", "threshold": 0.9, "graphs": "scene_graph"}', "[1, 2]"):
        config.write_text(bad)
        try:
            experiment.default_ask_policy()
        except experiment.AskConfigError as err:
            assert str(config) in str(err)
        else:
            raise AssertionError(f"{bad!r} was read as an asking point")
    config.write_text('{"signal": "graph", "threshold": 0.9, "graphs": ["scene_graph", "scene_graph_ask"]}')
    assert experiment.default_ask_policy().graphs == ("scene_graph", "scene_graph_ask")
    config.write_text("{")
    result = CliRunner().invoke(main, ["experiment", "table1", "--data", str(SAMPLE_SIM), "--split", "val", "--out",
                                       str(tmp_path / "t1"), "--quiet"])
    assert result.exit_code == 1 and "not an asking point" in result.output
    assert not (tmp_path / "t1" / "table1.json").exists()


def test_a_perfect_asker_asks_first_the_scenes_only_the_person_gets_right():
    # confidences mislead: the one scene the correction saves is the robot's most confident
    scenes = [outcome(0.9, False, True), outcome(0.1, True, True), outcome(0.2, True, False), outcome(0.3, True, True)]
    own, fixed = hits_at_1(scenes, "SceneText-BERT"), hits_at_1(scenes, "SceneText-Interv-BERT")
    curves = policy_curves([o.plans["SceneText-BERT"].signal("grasp") for o in scenes], own, fixed)
    perfect = {round(p["asked_percent"]): p["R@1"] for p in curves["perfect asker"]}
    own = {round(p["asked_percent"]): p["R@1"] for p in curves["committed signal"]}
    assert perfect[0] == own[0] == 75.0 and perfect[25] == 100.0
    assert own[25] == 75.0 and own[50] == 50.0 and own[100] == 75.0
