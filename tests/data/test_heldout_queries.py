import json
from pathlib import Path

from click.testing import CliRunner

from hitlgrasp.cli import main
from hitlgrasp.data.heldout_queries import heldout_queries
from hitlgrasp.data.records import SceneRecords
from tiny import SAMPLE_SIM


def test_each_phrasing_writes_its_own_seeded_queries_and_an_absent_one_per_image(tmp_path: Path):
    records = SceneRecords(SAMPLE_SIM, "all")
    held, dev = heldout_queries(records), heldout_queries(records, phrasing="dev")
    assert held == heldout_queries(records) and len(held) == len(dev)
    assert {q["style"] for q in dev} == {"dev", "dev-absent"}
    assert [q["text"] for q in held] != [q["text"] for q in dev]
    assert sum(q["subject"] is None for q in dev) == len(records)


def test_the_command_writes_json_lines_and_keeps_a_file_it_did_not_write(tmp_path: Path):
    out = tmp_path / "dev.jsonl"
    args = ["data", "heldout-queries", "--data", str(SAMPLE_SIM), "--split", "all", "--phrasing", "dev", "--out",
            str(out)]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    lines = [json.loads(line) for line in out.read_text().splitlines()]
    assert lines and all(set(q) == {"image_id", "text", "subject", "style"} for q in lines)
    again = CliRunner().invoke(main, args)
    assert again.exit_code != 0 and "--force" in again.output
    assert [json.loads(line) for line in out.read_text().splitlines()] == lines
