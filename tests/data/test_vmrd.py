from pathlib import Path

import pytest

from hitlgrasp.data.vmrd import DatasetError, annotation_xml, grasp_lines, parse_grasps, read_scene, write_scene


def test_reads_paper_example(vmrd_root: Path):
    scene = read_scene(vmrd_root, "00001")
    assert (scene.width, scene.height) == (200, 150)
    assert [o.name for o in scene.objects] == ["mobile phone", "box", "notebook", "apple"]
    assert scene.object(1).box == (30, 40, 60, 60)  # 1-based in the file, 0-based in memory
    assert scene.object(2).children == (1,) and scene.object(2).fathers == (3,)
    assert len(scene.grasps) == 3
    assert scene.grasps[2].object_index == 4 and scene.grasps[2].token == "1"
    phone_grasp = scene.grasps_of(1)[0]
    assert (phone_grasp.x, phone_grasp.y, phone_grasp.w, phone_grasp.h) == (46, 51, 20, 10)


def test_write_read_round_trip(vmrd_root: Path, tmp_path: Path):
    scene = read_scene(vmrd_root, "00001")
    out = tmp_path / "copy"
    write_scene(out, scene)
    again = read_scene(out, "00001")
    assert again.objects == scene.objects
    assert [g.object_index for g in again.grasps] == [g.object_index for g in scene.grasps]
    for a, b in zip(again.grasps, scene.grasps):
        assert a.grasp.jaccard(b.grasp) == pytest.approx(1.0)
    assert annotation_xml(again) == annotation_xml(scene)
    assert grasp_lines(again) == grasp_lines(scene)


def test_bad_grasp_line_is_reported_with_line_number(tmp_path: Path):
    path = tmp_path / "g.txt"
    path.write_text("1 2 3 4 5 6 7 8 1 0\n1 2 x 4 5 6 7 8 1 0\n1 2 3\n")
    with pytest.raises(DatasetError) as err:
        parse_grasps(path)
    text = str(err.value)
    assert "line 2 field 3" in text and "line 3" in text


def test_four_corners_must_form_a_rectangle_in_any_order(tmp_path: Path):
    path = tmp_path / "g.txt"
    # an upright rectangle given from its top-right corner going down: its angle folds to +90 degrees
    path.write_text("165.76 121.46 165.76 163.90 154.29 163.90 154.28 121.46 1 0\n")
    assert len(parse_grasps(path)) == 1
    path.write_text("165.76 121.46 165.76 163.90 154.29 163.90 154.28 60.00 1 0\n")  # one corner moved
    with pytest.raises(DatasetError, match="do not form a rectangle"):
        parse_grasps(path)
