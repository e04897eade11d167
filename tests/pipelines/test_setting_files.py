from pathlib import Path

import pytest

from hitlgrasp.pipelines.setting_files import read_setting


class SettingError(ValueError):
    pass


def read(path: Path) -> int:
    return read_setting(path, lambda setting: int(setting["count"]), -1, "a count", SettingError)


def test_the_file_is_read_and_its_absence_falls_back(tmp_path: Path):
    (tmp_path / "a.json").write_text('{"count": 3}')
    assert read(tmp_path / "a.json") == 3
    assert read(tmp_path / "missing.json") == -1


@pytest.mark.parametrize("text", ["{not json", "[1, 2]", '{"other": 1}', '{"count": "many"}', ""])
def test_a_malformed_file_is_an_error_that_names_it(tmp_path: Path, text: str):
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(SettingError, match=f"{path}: not a count"):
        read(path)
