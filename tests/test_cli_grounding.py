"""`hitlgrasp train|eval grounding` and `hitlgrasp ground` end to end with a tiny model on the sample set."""

import json
from pathlib import Path

import pytest
import torch
from click.testing import CliRunner
from PIL import Image

from hitlgrasp.cli import main
from tiny import SAMPLE_SIM, tiny_grounding


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp("grounding")
    config = tmp / "tiny.json"
    data = tiny_grounding().to_json()
    data["model"].pop("vocabulary")  # built from the training text
    config.write_text(json.dumps(data))
    result = run("train", "grounding", "--data", SAMPLE_SIM, "--config", config, "--out", tmp / "run", "--quiet")
    assert result.exit_code == 0, result.output
    return tmp / "run"


def test_eval_on_the_root_descriptions_and_on_a_query_file(trained: Path, tmp_path: Path):
    out = tmp_path / "m.json"
    result = run("eval", "grounding", "--data", SAMPLE_SIM, "--split", "all", "--checkpoint", trained,
                 "--phrasing", "robot", "--limit", "2", "--json", out)
    assert result.exit_code == 0, result.output
    metrics = json.loads(out.read_text())
    assert {"acc@0.5", "n", "rejected_absent", "rejected_present"} <= set(metrics)
    assert metrics["n_absent"] == 2 and metrics["encoder"] == "transformer"
    queries = tmp_path / "q.jsonl"
    queries.write_text(json.dumps({"image_id": "00001", "text": "the cans on the paper", "subject": 2}) + "\n"
                       + json.dumps({"image_id": "00001", "text": "the banana", "subject": None}) + "\n")
    result = run("eval", "grounding", "--data", SAMPLE_SIM, "--checkpoint", trained, "--queries", queries,
                 "--json", out)
    assert result.exit_code == 0, result.output
    assert json.loads(out.read_text())["n"] == 2
    result = run("eval", "grounding", "--data", SAMPLE_SIM, "--checkpoint", trained, "--encoder", "bert")
    assert result.exit_code == 1 and "transformer, not bert" in result.output


@pytest.mark.parametrize(("line", "words"), [
    ('{"image_id": "99999", "text": "cup", "subject": 1}', "not an image"),
    ('{"image_id": "00001", "text": "cup", "subject": 42}', "no object with index 42"),
    ('{"image_id": "00001", "text": "", "subject": 1}', "non-empty"),
    ('{"image_id": "00001", "text": "cup"}', "expected an object"),
    ("not json", "not JSON"),
])
def test_bad_query_files_name_the_line(trained: Path, tmp_path: Path, line: str, words: str):
    queries = tmp_path / "q.jsonl"
    queries.write_text(line + "\n")
    result = run("eval", "grounding", "--data", SAMPLE_SIM, "--checkpoint", trained, "--queries", queries)
    assert result.exit_code == 1 and words in result.output and "line 1" in result.output, result.output
    assert "Traceback" not in result.output


def test_ground_any_image_file(trained: Path, tmp_path: Path):
    picture = tmp_path / "scene.png"
    Image.open(SAMPLE_SIM / "JPEGImages" / "00001.jpg").resize((160, 120)).save(picture)
    result = run("ground", picture, "the cans on the paper", "--checkpoint", trained, "--json")
    assert result.exit_code == 0, result.output
    answer = json.loads(result.output)
    assert answer["found"] in (True, False) and 0 <= answer["score"] <= 1
    assert answer["read_as"] == "the cans on the paper"  # the tiny model mends nothing
    if answer["found"]:
        x1, y1, x2, y2 = answer["box"]
        assert 0 <= x1 <= x2 <= 160 and 0 <= y1 <= y2 <= 120  # in the image's own pixels


@pytest.mark.parametrize(("image", "text", "words"), [
    ("scene.png", "", "empty"), ("scene.png", "x" * 10_000, "characters"), ("missing.png", "the cup", "missing image"),
    ("corrupt.png", "the cup", "corrupt"), ("scene.png", "?!", "no words"),
])
def test_ground_refuses_what_it_cannot_read(trained: Path, tmp_path: Path, image: str, text: str, words: str):
    Image.new("RGB", (40, 30)).save(tmp_path / "scene.png")
    (tmp_path / "corrupt.png").write_bytes(b"\x89PNG\r\n\x1a\n not really")
    result = run("ground", tmp_path / image, text, "--checkpoint", trained)
    assert result.exit_code == 1 and words in result.output and "Traceback" not in result.output, result.output


def test_export_writes_half_precision_weights_that_still_load(trained: Path, tmp_path: Path):
    from safetensors.torch import load_file

    from hitlgrasp.registry import load

    out = tmp_path / "shipped"
    result = run("export", trained, "--out", out)
    assert result.exit_code == 0, result.output
    tensors = load_file(str(out.with_suffix(".safetensors")))
    assert all(t.dtype != torch.float32 for t in tensors.values()) and not any(k.startswith("optim") for k in tensors)
    model = load(out).model
    assert next(model.parameters()).dtype == torch.float32
    assert run("export", trained, "--out", out).exit_code == 1  # no silent overwrite
