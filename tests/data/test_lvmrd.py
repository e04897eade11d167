from pathlib import Path

from hitlgrasp.data.lvmrd import LvmrdAnnotation, build_lvmrd, read_lvmrd, write_lvmrd
from hitlgrasp.data.vmrd import read_scene


def test_descriptions_stacking_first_then_left_right(vmrd_root: Path):
    scene = read_scene(vmrd_root, "00001")
    ann = build_lvmrd(scene, seed=3)
    relations = [d.relation for d in ann.descriptions if d.style == "robot"]
    first_side = relations.index("left") if "left" in relations else len(relations)
    assert set(relations[:first_side]) == {"on", "under"}
    assert set(relations[first_side:]) == {"left", "right"}
    texts = {d.text for d in ann.descriptions if d.style == "robot"}
    assert {"mobile phone on notebook", "notebook under mobile phone", "apple right of notebook"} <= texts
    # several phrasings of each fact
    assert sum(1 for d in ann.descriptions if (d.subject, d.relation, d.object, d.style) == (1, "on", 2, "robot")) >= 2


def test_grasp_descriptions_have_collision_free_subjects(vmrd_root: Path):
    scene = read_scene(vmrd_root, "00001")
    ann = build_lvmrd(scene)
    grasp = ann.grasp_descriptions()
    assert grasp and {d.subject for d in grasp} == {1, 4}
    assert all(not d.grasp for d in ann.descriptions if d.subject in (2, 3))


def test_human_style_seeded_and_different_from_robot(vmrd_root: Path):
    scene = read_scene(vmrd_root, "00001")
    a = [d.text for d in build_lvmrd(scene, seed=1).descriptions if d.style == "human"]
    b = [d.text for d in build_lvmrd(scene, seed=1).descriptions if d.style == "human"]
    c = [d.text for d in build_lvmrd(scene, seed=2).descriptions if d.style == "human"]
    robot = {d.text for d in build_lvmrd(scene, seed=1).descriptions if d.style == "robot"}
    assert a == b and a != c
    assert not set(a) & robot


def test_json_round_trip(vmrd_root: Path, tmp_path: Path):
    ann = build_lvmrd(read_scene(vmrd_root, "00001"), seed=0)
    write_lvmrd(ann, tmp_path)
    again = read_lvmrd(tmp_path, "00001")
    assert again == ann
    assert LvmrdAnnotation.from_json(ann.to_json()) == ann
