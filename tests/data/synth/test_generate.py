"""The generator on tiny images: valid files, exact labels, byte-identical for a seed, resumable."""

from __future__ import annotations

import filecmp
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from hitlgrasp.data.lvmrd import read_lvmrd
from hitlgrasp.data.synth.generate import GenerateOptions, generate
from hitlgrasp.data.validate import validate_root
from hitlgrasp.data.vmrd import list_image_ids, read_scene

SIZE = (128, 96)


def run(out: Path, scenes: int = 4, seed: int = 5, domain: str = "sim") -> Path:
    generate(GenerateOptions(out, scenes, seed, domain, *SIZE), progress=False)
    return out


@pytest.fixture(scope="module")
def generated(tmp_path_factory) -> Path:
    return run(tmp_path_factory.mktemp("gen") / "a")


def same_tree(a: Path, b: Path) -> bool:
    files_a = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file())
    files_b = sorted(p.relative_to(b) for p in b.rglob("*") if p.is_file())
    return files_a == files_b and all(filecmp.cmp(a / f, b / f, shallow=False) for f in files_a)


def test_generated_root_validates(generated: Path):
    report = validate_root(generated)
    assert report.ok, report.problems
    assert report.images == 4 and report.objects >= 8 and report.grasps > 0 and report.descriptions > 0
    for folder in ("Depth", "Segmentation", "Meta", "LVMRD", "ImageSets/Main"):
        assert (generated / folder).is_dir()


def test_labels_agree_with_segmentation(generated: Path):
    for image_id in list_image_ids(generated):
        scene = read_scene(generated, image_id)
        seg = np.array(Image.open(generated / "Segmentation" / f"{image_id}.png"))
        assert seg.shape == (SIZE[1], SIZE[0])
        for obj in scene.objects:
            ys, xs = np.nonzero(seg == obj.index)
            assert (xs.min(), ys.min(), xs.max() + 1, ys.max() + 1) == obj.box
        for label in scene.grasps:  # no grasp on a hidden part: its centre shows its own object
            assert seg[int(label.grasp.y), int(label.grasp.x)] == label.object_index


def test_surface_labels_follow_the_tree(generated: Path):
    for image_id in list_image_ids(generated):
        scene = read_scene(generated, image_id)
        lvmrd = read_lvmrd(generated, image_id)
        covered = {o.index for o in scene.objects if o.children}
        for label, surface in zip(scene.grasps, lvmrd.surface):
            assert surface == (label.object_index not in covered)


def test_depth_is_metric(generated: Path):
    depth = np.array(Image.open(generated / "Depth" / "00001.png")).astype(float) / 1000
    assert 0.2 < np.median(depth) < 1.5


def test_same_seed_byte_identical_and_resumes(generated: Path, tmp_path: Path):
    again = run(tmp_path / "b")
    assert same_tree(generated, again)
    (again / "LVMRD" / "00004.json").unlink()  # an interrupted scene is redone
    (again / "JPEGImages" / "00004.jpg").unlink()
    run(again)
    assert same_tree(generated, again)


def test_other_seed_and_real_domain_differ(generated: Path, tmp_path: Path):
    other = run(tmp_path / "c", seed=6)
    assert not filecmp.cmp(generated / "JPEGImages" / "00001.jpg", other / "JPEGImages" / "00001.jpg", shallow=False)
    real = run(tmp_path / "r", scenes=1, domain="real")
    assert validate_root(real).ok


def test_resume_into_a_folder_of_other_scenes_is_refused(generated: Path):
    with pytest.raises(ValueError, match="already holds sim scenes"):
        run(generated, domain="real")
    with pytest.raises(ValueError, match="seed 5"):
        run(generated, seed=9)


def tree_snapshot(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in root.rglob("*") if p.is_file()}


def test_generating_into_a_root_it_did_not_make_changes_nothing(vmrd_root: Path):
    before = tree_snapshot(vmrd_root)
    with pytest.raises(ValueError, match="did not generate"):
        run(vmrd_root)
    assert tree_snapshot(vmrd_root) == before


def test_resuming_with_fewer_scenes_would_drop_ids_and_is_refused(generated: Path, tmp_path: Path):
    before = tree_snapshot(generated)
    with pytest.raises(ValueError, match="beyond --scenes 2"):
        run(generated, scenes=2)
    assert tree_snapshot(generated) == before
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match="not a folder"):
        run(tmp_path / "file")
