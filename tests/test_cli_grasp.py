"""`hitlgrasp train grasp` and `hitlgrasp eval grasp` end to end on the sample set with a tiny model."""

import json
from pathlib import Path

from click.testing import CliRunner

from hitlgrasp.cli import main
from tiny import SAMPLE_SIM, tiny_config, tiny_settings


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def write_config(path: Path, **model) -> Path:
    from dataclasses import asdict

    path.write_text(json.dumps({"model": tiny_config(**model).to_json(), "train": asdict(tiny_settings())}))
    return path


def test_train_then_eval(tmp_path: Path):
    config = write_config(tmp_path / "tiny.json")
    result = run("train", "grasp", "--data", SAMPLE_SIM, "--config", config, "--out", tmp_path / "run", "--quiet")
    assert result.exit_code == 0, result.output
    out = tmp_path / "m.json"
    result = run("eval", "grasp", "--data", SAMPLE_SIM, "--split", "all", "--checkpoint", tmp_path / "run",
                 "--mode", "oracle", "--json", out)
    assert result.exit_code == 0, result.output
    metrics = json.loads(out.read_text())
    assert {f"R@{k}" for k in (1, 3, 5, 10)} | {f"P@{k}" for k in (1, 3, 5, 10)} <= set(metrics)
    assert "R@1" in result.output and not metrics["flip_test"]
    result = run("eval", "grasp", "--data", SAMPLE_SIM, "--split", "all", "--checkpoint", tmp_path / "run",
                 "--mode", "oracle", "--flip-test", "--json", out)
    assert result.exit_code == 0 and "test-time flip" in result.output, result.output
    assert json.loads(out.read_text())["flip_test"]
    # an End2End question to a K-GPN model still works; the reverse is refused
    assert run("eval", "grasp", "--data", SAMPLE_SIM, "--split", "all", "--checkpoint", tmp_path / "run",
               "--mode", "end2end", "--limit", "2").exit_code == 0


def test_train_with_two_processes(tmp_path: Path):
    config = write_config(tmp_path / "tiny.json")
    result = run("train", "grasp", "--data", SAMPLE_SIM, "--config", config, "--out", tmp_path / "run", "--quiet",
                 "--processes", 2)
    assert result.exit_code == 0, result.output
    info = json.loads((tmp_path / "run" / "last.json").read_text())
    assert info["processes"] == 2 and info["global_step"] == 2


def test_oracle_on_end2end_model_is_refused(tmp_path: Path):
    config = write_config(tmp_path / "e2e.json", use_k=False, surface_head=False)
    assert run("train", "grasp", "--data", SAMPLE_SIM, "--config", config, "--out", tmp_path / "e2e",
               "--quiet").exit_code == 0
    result = run("eval", "grasp", "--data", SAMPLE_SIM, "--split", "all", "--checkpoint", tmp_path / "e2e",
                 "--mode", "oracle")
    assert result.exit_code == 1 and "End2End" in result.output
    result = run("eval", "grasp", "--data", SAMPLE_SIM, "--split", "all", "--checkpoint", tmp_path / "e2e",
                 "--mode", "end2end", "--any-free", "--limit", "2")
    assert result.exit_code == 0 and "any collision-free object" in result.output, result.output
    result = run("eval", "grasp", "--data", SAMPLE_SIM, "--split", "all", "--checkpoint", tmp_path / "e2e",
                 "--mode", "oracle", "--any-free")
    assert result.exit_code == 1


def test_bad_inputs_give_one_line(tmp_path: Path):
    result = run("eval", "grasp", "--data", SAMPLE_SIM, "--checkpoint", tmp_path / "nothing", "--mode", "oracle")
    assert result.exit_code == 1 and "not found" in result.output and "Traceback" not in result.output
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"model": {"wings": 2}}))
    result = run("train", "grasp", "--data", SAMPLE_SIM, "--config", bad, "--out", tmp_path / "x")
    assert result.exit_code == 1 and "unknown" in result.output
    result = run("eval", "grasp", "--data", SAMPLE_SIM, "--split", "val", "--checkpoint", tmp_path / "nothing",
                 "--mode", "oracle")
    assert result.exit_code == 1
