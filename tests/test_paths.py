import os
import subprocess
import sys
from pathlib import Path

from hitlgrasp import paths


def test_default_root_is_the_checkout():
    assert (paths.PROJECT_ROOT / "pyproject.toml").exists()
    assert paths.DEFAULT_GRASP_WEIGHTS["oracle"].parent == paths.WEIGHTS


def test_hitlgrasp_home_moves_samples_configs_and_weights(tmp_path: Path):
    env = {**os.environ, "HITLGRASP_HOME": str(tmp_path)}
    out = subprocess.run([sys.executable, "-c", "from hitlgrasp import paths; print(paths.WEIGHTS, paths.SAMPLES)"],
                         env=env, capture_output=True, text=True, check=True).stdout.split()
    assert out == [str(tmp_path / "weights"), str(tmp_path / "samples")]
