"""Each malformed-file case gives one clear line naming file and field."""

from pathlib import Path

import pytest

from hitlgrasp.data.build import build_lvmrd_root
from hitlgrasp.data.validate import validate_root

from conftest import PAPER_EXAMPLE_GRASPS, PAPER_EXAMPLE_XML, write_vmrd_root


def test_valid_root(vmrd_root: Path):
    report = validate_root(vmrd_root)
    assert report.ok, report.problems
    assert (report.images, report.objects, report.grasps) == (1, 4, 3)


CORRUPTIONS = {
    "unknown class": (PAPER_EXAMPLE_XML.replace("<name>apple</name>", "<name>spaceship</name>"), None,
                      "object[3]/name"),
    "box outside": (PAPER_EXAMPLE_XML.replace("<xmax>171</xmax>", "<xmax>400</xmax>"), None, "object[3]/bndbox"),
    "malformed number": (PAPER_EXAMPLE_XML.replace("<ymin>51</ymin>", "<ymin>5l</ymin>"), None,
                         "object[3]/bndbox/ymin"),
    "malformed xml": (PAPER_EXAMPLE_XML.replace("</annotation>", "<annotation>"), None, "xml"),
    "cycle": (PAPER_EXAMPLE_XML.replace("<index>3</index><father/>", "<index>3</index><father><num>1</num></father>"),
              None, "father/children"),
    "unknown grasp object": (None, PAPER_EXAMPLE_GRASPS.replace("145 60 165 60 165 70 145 70 4 1",
                                                                "145 60 165 60 165 70 145 70 9 1"), "line 3"),
    "unknown father": (PAPER_EXAMPLE_XML.replace("<father><num>2</num></father>", "<father><num>7</num></father>"),
                       None, "object[0]/father"),
    "father twice": (PAPER_EXAMPLE_XML.replace("<father><num>2</num></father>",
                                               "<father><num>2</num><num>2</num></father>"), None, "object[0]/father"),
}


@pytest.mark.parametrize("case", sorted(CORRUPTIONS))
def test_corrupted_variant_reports_file_and_field(tmp_path: Path, case: str):
    xml, grasps, field = CORRUPTIONS[case]
    root = write_vmrd_root(tmp_path / case.replace(" ", "_"), xml or PAPER_EXAMPLE_XML,
                           grasps or PAPER_EXAMPLE_GRASPS)
    report = validate_root(root)
    assert not report.ok
    lines = [str(p) for p in report.problems]
    assert any(field in line and ("00001.xml" in line or "00001.txt" in line) for line in lines), lines


def test_missing_and_corrupt_image(vmrd_root: Path):
    image = vmrd_root / "JPEGImages" / "00001.jpg"
    image.write_bytes(b"not a jpeg")
    assert "corrupt" in str(validate_root(vmrd_root).problems[0])
    image.unlink()
    assert "missing image" in str(validate_root(vmrd_root).problems[0])


def test_not_a_vmrd_root(tmp_path: Path):
    assert "not a VMRD root" in str(validate_root(tmp_path).problems[0])


def test_build_lvmrd_then_validate(vmrd_root: Path, tmp_path: Path):
    write_vmrd_root(vmrd_root, PAPER_EXAMPLE_XML.replace("<name>apple</name>", "<name>spaceship</name>"),
                    image_id="00002")
    report = build_lvmrd_root(vmrd_root, tmp_path / "lvmrd", progress=False)
    assert report.built == ["00001"] and report.dropped_ids == ["00002"] and report.dropped  # dropped, reported
    check = validate_root(tmp_path / "lvmrd")
    assert check.ok, check.problems
    assert check.descriptions > 0
    assert (tmp_path / "lvmrd" / "ImageSets" / "Main" / "train.txt").exists()


def test_corrupt_lvmrd_json_is_reported(vmrd_root: Path, tmp_path: Path):
    out = tmp_path / "lvmrd"
    build_lvmrd_root(vmrd_root, out, progress=False)
    (out / "LVMRD" / "00001.json").write_text("{not json")
    lines = [str(p) for p in validate_root(out).problems]
    assert any("00001.json" in line and "json" in line for line in lines)


def _lvmrd_root(vmrd_root: Path, tmp_path: Path) -> Path:
    out = tmp_path / "lvmrd"
    build_lvmrd_root(vmrd_root, out, progress=False)
    assert validate_root(out).ok
    return out


def _edit_lvmrd(root: Path, edit) -> list[str]:
    import json

    path = root / "LVMRD" / "00001.json"
    data = json.loads(path.read_text())
    edit(data)
    path.write_text(json.dumps(data))
    return [str(p) for p in validate_root(root).problems]


def _flip_first_grasp_flag(data: dict) -> None:
    data["descriptions"][0]["grasp"] = not data["descriptions"][0]["grasp"]


def _swap_first_relation(data: dict) -> None:
    first = data["descriptions"][0]
    first["relation"] = {"on": "under", "under": "on", "left": "right", "right": "left"}[first["relation"]]


@pytest.mark.parametrize("edit, field", [
    (lambda d: d.update(extra=1), "unknown keys extra"),
    (lambda d: d["scene_graph"].update(under=[]), "unknown keys under"),
    (lambda d: d.update(version=2), "version"),
    (lambda d: d["descriptions"][0].pop("style"), "descriptions[0]/style"),
    (lambda d: d["scene_graph"].update(left=[[3, 1]]), "scene_graph/left"),
    (_flip_first_grasp_flag, "descriptions[0]/grasp"),
    (_swap_first_relation, "does not show"),
])
def test_hand_edited_lvmrd_disagreeing_with_its_scene(vmrd_root: Path, tmp_path: Path, edit, field: str):
    lines = _edit_lvmrd(_lvmrd_root(vmrd_root, tmp_path), edit)
    assert any("00001.json" in line and field in line for line in lines), lines


def test_split_files_must_not_share_or_repeat_images(vmrd_root: Path, tmp_path: Path):
    root = _lvmrd_root(vmrd_root, tmp_path)
    folder = root / "ImageSets" / "Main"
    (folder / "test.txt").write_text("00001\n00001\n")
    lines = [str(p) for p in validate_root(root).problems]
    assert any("test.txt" in line and "listed twice" in line for line in lines), lines
    assert any("test.txt" in line and "also in" in line for line in lines), lines
    (folder / "val.txt").unlink()
    assert any("val.txt" in str(p) and "missing" in str(p) for p in validate_root(root).problems)
    (folder.parent / "Main").rename(folder.parent / "Moved")
    (folder.parent / "Main").write_text("not a folder")
    assert any("not a folder" in str(p) for p in validate_root(root).problems)


def test_an_image_in_another_format_is_refused(vmrd_root: Path):
    from PIL import Image

    Image.new("RGB", (200, 150)).save(vmrd_root / "JPEGImages" / "00001.jpg", "GIF")
    assert "not a JPEG image" in str(validate_root(vmrd_root).problems[0])
