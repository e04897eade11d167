"""The Python examples of docs/development.md run as written (from the checkout's root, committed weights)."""

import re

import pytest

from hitlgrasp.paths import PROJECT_ROOT

EXAMPLES = re.findall(r"```python\n(.*?)```", (PROJECT_ROOT / "docs" / "development.md").read_text(), re.S)


def test_the_guide_has_python_examples():
    assert len(EXAMPLES) >= 2


@pytest.mark.parametrize("code", EXAMPLES, ids=lambda code: code.splitlines()[0][:40])
def test_a_python_example_runs(code, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("HITLGRASP_CACHE", str(tmp_path / "cache"))
    monkeypatch.chdir(PROJECT_ROOT)
    exec(compile(code, "docs/development.md", "exec"), {})
    assert capsys.readouterr().out.strip()  # each example prints what it shows
