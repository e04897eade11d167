"""`hitlgrasp train grasp` and `hitlgrasp eval grasp` end to end on the sample set with a tiny model."""

import json
from pathlib import Path

from click.testing import CliRunner

from hitlgrasp.cli import main
from tiny import SAMPLE_SIM, tiny_run


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def write_config(path: Path, **model) -> Path:
    path.write_text(json.dumps(tiny_run(model=model).to_json()))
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



def test_a_model_with_the_class_input_trains_on_from_a_file_without_it_and_is_scored_named_or_not(tmp_path: Path):
    assert run("train", "grasp", "--data", SAMPLE_SIM, "--config", write_config(tmp_path / "a.json", object_context=8),
               "--out", tmp_path / "before", "--quiet").exit_code == 0
    config = write_config(tmp_path / "b.json", object_context=8, class_input=True)
    result = run("train", "grasp", "--data", SAMPLE_SIM, "--config", config, "--out", tmp_path / "run", "--quiet",
                 "--set", f'train.init_from="{tmp_path / "before" / "best"}"')
    assert result.exit_code == 0, result.output
    out = tmp_path / "m.json"
    for flag, said in (((), "told k's class"), (("--unnamed",), "k's class withheld")):
        result = run("eval", "grasp", "--data", SAMPLE_SIM, "--split", "all", "--checkpoint", tmp_path / "run",
                     "--mode", "oracle", "--json", out, *flag)
        assert result.exit_code == 0 and said in result.output, result.output
        assert json.loads(out.read_text())["unnamed"] == bool(flag)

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


def test_train_and_eval_help_list_the_registered_tasks():
    for group in ("train", "eval"):
        result = run(group, "--help")
        assert result.exit_code == 0 and "grasp" in result.output, result.output


def one_error_line(result) -> str:
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert result.exit_code == 1 and "Traceback" not in result.output, result.output
    assert len(lines) == 1, result.output
    return lines[0]


def test_a_wrongly_typed_config_value_is_one_line_naming_the_key(tmp_path: Path):
    for section, key, value in (("model", "use_k", "false"), ("train", "lr", "1e-3"), ("eval", "flip_test", 1)):
        bad = tmp_path / f"{key}.json"
        bad.write_text(json.dumps({section: {key: value}}))
        line = one_error_line(run("train", "grasp", "--data", SAMPLE_SIM, "--config", bad, "--out", tmp_path / "x"))
        assert f"{section}.{key}" in line and str(bad) in line
    assert not (tmp_path / "x").exists()  # nothing started


def test_set_overrides_any_key_and_is_checked_like_the_file(tmp_path: Path):
    config = write_config(tmp_path / "tiny.json")
    for override, words in (("train.lr=abc", "train.lr"), ("train.lrr=1", "train.lrr: unknown key"),
                            ("train.batch_size=0", "train.batch_size"), ("model.backbone=vgg", "model.backbone"),
                            ("lr=1", "SECTION.KEY=VALUE")):
        line = one_error_line(run("train", "grasp", "--data", SAMPLE_SIM, "--config", config, "--out",
                                  tmp_path / "x", "--set", override))
        assert words in line, line
    out = tmp_path / "run"
    result = run("train", "grasp", "--data", SAMPLE_SIM, "--config", config, "--out", out, "--quiet",
                 "--set", "train.lr=5e-4", "--set", "model.use_k=false", "--set", "model.surface_head=false")
    assert result.exit_code == 0, result.output
    recorded = json.loads((out / "last.json").read_text())["config"]
    assert recorded["train"]["lr"] == 5e-4 and recorded["model"]["use_k"] is False


def test_eval_refuses_what_it_could_not_write_before_any_work(tmp_path: Path):
    result = run("eval", "grasp", "--data", SAMPLE_SIM, "--split", "all", "--mode", "oracle",
                 "--json", tmp_path / "missing" / "m.json")
    assert "does not exist" in one_error_line(result)
    result = run("eval", "grasp", "--data", SAMPLE_SIM, "--split", "all", "--mode", "oracle",
                 "--set", "model.use_k=false")
    assert "eval section" in one_error_line(result)


def test_training_into_a_folder_of_another_task_is_refused(tmp_path: Path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "last.json").write_text(json.dumps({"task": "captioner", "config": {}}))
    (out / "last.safetensors").write_bytes(b"")
    config = write_config(tmp_path / "tiny.json")
    line = one_error_line(run("train", "grasp", "--data", SAMPLE_SIM, "--config", config, "--out", out, "--quiet"))
    assert "not a grasp training checkpoint" in line


def test_a_broken_training_file_stops_training_before_its_first_step(tmp_path: Path):
    import shutil

    root = tmp_path / "root"
    shutil.copytree(SAMPLE_SIM, root)
    train_id = (root / "ImageSets" / "Main" / "train.txt").read_text().split()[-1]
    image = root / "JPEGImages" / f"{train_id}.jpg"
    image.write_bytes(image.read_bytes()[:500])  # a half-downloaded file
    config = write_config(tmp_path / "tiny.json")
    result = run("train", "grasp", "--data", root, "--config", config, "--out", tmp_path / "run", "--quiet")
    assert result.exit_code == 1 and f"{train_id}.jpg" in result.output and "Traceback" not in result.output
    assert not (tmp_path / "run").exists()
