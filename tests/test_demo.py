"""`hitlgrasp demo` on the bundled samples: the real loop with the committed weights."""

from pathlib import Path

from click.testing import CliRunner

from hitlgrasp.cli import main
from hitlgrasp.commands.experiment import default_ask_policy
from hitlgrasp.pipelines.ask import SIGNAL_WORDS


def test_demo_explains_asks_grounds_and_grasps_three_scenes(tmp_path: Path, monkeypatch):
    monkeypatch.setenv("HITLGRASP_CACHE", str(tmp_path / "cache"))
    result = CliRunner().invoke(main, ["demo", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    scenes = result.output.count("robot says")
    assert scenes in (3, 4)  # three, and a fourth where the person corrects the robot when none of them did
    assert result.output.count("grounding (bert)") == scenes
    assert result.output.count("and asks\n") + result.output.count("and goes on\n") == scenes
    assert "the person types" in result.output
    words = SIGNAL_WORDS[default_ask_policy().signal]
    assert result.output.count(f", {words}") == scenes  # why it asked or went on, in words, in every scene
    assert len(list(tmp_path.glob("sim_*.png"))) == scenes
