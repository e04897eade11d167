"""`hitlgrasp demo` on the bundled samples: the whole loop that exists so far, with the committed weights."""

from pathlib import Path

from click.testing import CliRunner

from hitlgrasp.cli import main
from hitlgrasp.paths import DEFAULT_GROUNDING_WEIGHTS


def test_demo_explains_grounds_and_grasps_three_scenes(tmp_path: Path):
    result = CliRunner().invoke(main, ["demo", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert result.output.count("robot says") == 3 and result.output.count("a person types") == 3
    assert "K-GPN grasp for the" in result.output
    if DEFAULT_GROUNDING_WEIGHTS["bert"].with_suffix(".json").exists():
        assert result.output.count("grounding (bert)") == 3
    assert len(list(tmp_path.glob("sim_*.png"))) == 3
