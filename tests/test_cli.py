"""The user-facing commands: clear one-line errors and exit codes, never tracebacks."""

from pathlib import Path

from click.testing import CliRunner
from PIL import Image

from hitlgrasp.cli import main

from conftest import PAPER_EXAMPLE_XML, write_vmrd_root


def run(*args: str):
    return CliRunner().invoke(main, [str(a) for a in args])


def test_validate_ok_prints_one_summary_line(vmrd_root: Path):
    result = run("data", "validate", vmrd_root)
    assert result.exit_code == 0, result.output
    assert result.output.strip().splitlines() == ["OK: 1 images, 4 objects, 3 grasps, 0 descriptions"]


def test_validate_bad_root_exits_non_zero_without_traceback(tmp_path: Path):
    root = write_vmrd_root(tmp_path / "bad", PAPER_EXAMPLE_XML.replace("<name>apple</name>", "<name>rocket</name>"))
    result = run("data", "validate", root)
    assert result.exit_code == 1
    assert "Traceback" not in result.output
    assert "00001.xml: object[3]/name: unknown class 'rocket'" in result.output


def test_build_lvmrd_and_show(vmrd_root: Path, tmp_path: Path):
    out = tmp_path / "lvmrd"
    result = run("data", "build-lvmrd", vmrd_root, "--out", out)
    assert result.exit_code == 0, result.output
    assert run("data", "validate", out).exit_code == 0
    png = tmp_path / "show.png"
    result = run("data", "show", out, "00001", "--out", png)
    assert result.exit_code == 0, result.output
    with Image.open(png) as image:
        assert image.size == (200, 150)


def test_build_in_place_refused(vmrd_root: Path):
    result = run("data", "build-lvmrd", vmrd_root, "--out", vmrd_root)
    assert result.exit_code == 1 and "not empty" in result.output
    result = run("data", "build-lvmrd", vmrd_root, "--out", vmrd_root, "--overwrite")
    assert result.exit_code == 1 and "must differ" in result.output


def test_show_unknown_id(vmrd_root: Path, tmp_path: Path):
    result = run("data", "show", vmrd_root, "99999", "--out", tmp_path / "x.png")
    assert result.exit_code == 1 and "99999" in result.output


def test_an_internal_error_is_one_line_with_its_own_exit_code(monkeypatch, vmrd_root: Path):
    import hitlgrasp.data.validate as validate

    def broken(root):
        raise RuntimeError("something nobody expected\nsecond line")

    monkeypatch.setattr(validate, "validate_root", broken)
    result = run("data", "validate", vmrd_root)
    assert result.exit_code == 3 and "Traceback" not in result.output
    assert result.output.strip().splitlines() == [
        "internal error: RuntimeError: something nobody expected (this is a bug; rerun with --debug for the traceback)"]
    result = CliRunner().invoke(main, ["--debug", "data", "validate", str(vmrd_root)])
    assert isinstance(result.exception, RuntimeError)


def test_an_error_of_the_machine_is_one_line_and_exit_one(monkeypatch, vmrd_root: Path):
    import hitlgrasp.data.validate as validate

    def refused(root):
        raise PermissionError(13, "Permission denied", str(root))

    monkeypatch.setattr(validate, "validate_root", refused)
    result = run("data", "validate", vmrd_root)
    assert result.exit_code == 1 and result.output.strip() == f"{vmrd_root}: Permission denied"


def test_usage_errors_exit_with_two():
    assert run("data", "validate").exit_code == 2
    assert run("nonsense").exit_code == 2


def test_commands_never_write_into_data_they_did_not_make(vmrd_root: Path, tmp_path: Path):
    image = vmrd_root / "JPEGImages" / "00001.jpg"
    before = image.read_bytes()
    result = run("data", "show", vmrd_root, "00001", "--out", image)
    assert result.exit_code == 1 and "inside the dataset" in result.output
    assert image.read_bytes() == before
    existing = tmp_path / "mine.png"
    existing.write_bytes(b"keep")
    assert run("data", "show", vmrd_root, "00001", "--out", existing).exit_code == 1
    assert existing.read_bytes() == b"keep"
    assert run("data", "show", vmrd_root, "00001", "--out", existing, "--force").exit_code == 0
    taken = tmp_path / "taken"
    taken.mkdir()
    (taken / "notes.txt").write_text("mine")
    result = run("data", "build-lvmrd", vmrd_root, "--out", taken)
    assert result.exit_code == 1 and "--overwrite" in result.output
    assert sorted(p.name for p in taken.iterdir()) == ["notes.txt"]
    assert run("data", "build-lvmrd", vmrd_root, "--out", taken, "--overwrite").exit_code == 0


def test_training_never_writes_into_a_folder_of_the_users(vmrd_root: Path, tmp_path: Path):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    result = run("train", "grasp", "--data", vmrd_root, "--out", mine)
    assert result.exit_code == 1 and "not a training run" in result.output
    other = tmp_path / "other"
    other.mkdir()
    (other / "last.json").write_text('{"task": "grounding"}')
    result = run("train", "grasp", "--data", vmrd_root, "--out", other)
    assert result.exit_code == 1 and "not a grasp training checkpoint" in result.output
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"] and sorted(p.name for p in other.iterdir()) == [
        "last.json"]


def test_export_refuses_a_missing_folder(tmp_path: Path):
    from hitlgrasp.paths import DEFAULT_GRASP_WEIGHTS

    result = run("export", DEFAULT_GRASP_WEIGHTS["oracle"], "--out", tmp_path / "missing" / "x")
    assert result.exit_code == 1 and "does not exist" in result.output
    assert not (tmp_path / "missing").exists()


def test_export_changes_a_setting_only_while_the_weights_still_load(tmp_path: Path):
    from hitlgrasp.registry import load

    source = Path("weights/scene_graph")
    out = tmp_path / "graph"
    assert run("export", source, "--out", out, "--set", "model.edge_threshold=0.4").exit_code == 0
    assert load(out).config.model.edge_threshold == 0.4
    assert load(out).config.model.hidden == load(source).config.model.hidden
    result = run("export", source, "--out", out, "--set", "model.hidden=16", "--force")
    assert result.exit_code == 1 and "does not fit" in result.output
    assert load(out).config.model.edge_threshold == 0.4  # the earlier export is still there, untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["graph.json", "graph.safetensors"]


def test_export_over_a_file_says_which_model_setting_it_drops(tmp_path: Path):
    from hitlgrasp.registry import load

    source = Path("weights/scene_graph")
    out = tmp_path / "graph"
    assert run("export", source, "--out", out, "--set", "model.edge_threshold=0.4").exit_code == 0
    result = run("export", source, "--out", out, "--force")  # from the run config again, without the --set
    assert result.exit_code == 0, result.output
    before = load(source).config.model.edge_threshold
    assert f"model.edge_threshold is {before}, 0.4 in the file replaced" in result.output
    assert "--set model.edge_threshold=0.4 keeps it" in result.output
    assert load(out).config.model.edge_threshold == before
    again = run("export", source, "--out", out, "--force")
    assert again.exit_code == 0 and "note:" not in again.output


def test_export_names_a_long_setting_it_drops_without_printing_it(tmp_path: Path):
    import json

    source = Path("weights/captioner")
    out = tmp_path / "captioner"
    ranker = json.loads(Path("weights/captioner.json").read_text())["config"]["model"]["beam_ranker"]
    assert ranker is not None
    assert run("export", source, "--out", out, "--set", "model.beam_ranker=null").exit_code == 0
    result = run("export", source, "--out", out, "--force")
    assert result.exit_code == 0, result.output
    assert "note: model.beam_ranker differs from the file replaced" in result.output
    assert str(ranker["weights"][0]) not in result.output


def test_export_averages_weights_with_another_run_of_the_same_task(tmp_path: Path):
    from safetensors.torch import load_file, save_file

    source = Path("weights/scene_graph")
    tripled = tmp_path / "tripled"
    assert run("export", source, "--out", tripled, "--full-precision").exit_code == 0
    tensors = load_file(f"{tripled}.safetensors")
    save_file({k: v * 3 if v.is_floating_point() else v for k, v in tensors.items()}, f"{tripled}.safetensors")
    out = tmp_path / "soup"
    result = run("export", source, "--out", out, "--full-precision", "--average-with", tripled)
    assert result.exit_code == 0, result.output
    soup, original = load_file(f"{out}.safetensors"), load_file(f"{source}.safetensors")
    name = next(k for k, v in original.items() if v.is_floating_point() and v.abs().sum() > 0)
    assert (soup[name] - 2 * original[name].float()).abs().max() < 1e-3
    assert str(tripled) in Path(f"{out}.json").read_text()


def test_export_refuses_to_average_with_a_checkpoint_of_another_task(tmp_path: Path):
    out = tmp_path / "soup"
    result = run("export", "weights/scene_graph", "--out", out, "--average-with", "weights/grasp_kgpn")
    assert result.exit_code == 1 and "a grasp checkpoint, not scenegraph" in result.output
    assert not list(tmp_path.iterdir())
