"""Seeded fuzzing of `hitlgrasp data validate`: every corrupted copy of a small root gives problem lines,
never an exception, a hang or a silent pass. One case per class of corruption, a few seeds each."""

from __future__ import annotations

import json
import os
import random
import re
import shutil
import time
from pathlib import Path

import pytest
from PIL import Image

from hitlgrasp.data.build import build_lvmrd_root
from hitlgrasp.data.validate import validate_root

from conftest import write_vmrd_root


@pytest.fixture(scope="module")
def pristine(tmp_path_factory) -> Path:
    vmrd = write_vmrd_root(tmp_path_factory.mktemp("fuzz") / "vmrd")
    out = vmrd.parent / "lvmrd"
    build_lvmrd_root(vmrd, out, progress=False)
    assert validate_root(out).ok
    return out


def files(root: Path, folder: str) -> list[Path]:
    return sorted((root / folder).iterdir())


def truncate(root: Path, rng: random.Random) -> None:
    path = rng.choice(files(root, "JPEGImages") + files(root, "Annotations") + files(root, "LVMRD"))
    data = path.read_bytes()
    path.write_bytes(data[: rng.randint(1, int(len(data) * 0.9))])


def random_bytes(root: Path, rng: random.Random) -> None:
    path = rng.choice(files(root, "Annotations") + files(root, "LVMRD") + files(root, "Grasps"))
    path.write_bytes(bytes(rng.randrange(256) for _ in range(rng.randint(1, 400))))


def not_a_file(root: Path, rng: random.Random) -> None:
    path = rng.choice(files(root, "Annotations") + files(root, "LVMRD") + files(root, "Grasps")
                      + files(root, "ImageSets/Main"))
    path.unlink()
    kind = rng.choice(["folder", "fifo", "loop"])
    if kind == "folder":
        path.mkdir()
    elif kind == "fifo":
        os.mkfifo(path)
    else:
        path.symlink_to(path)


def huge_image(root: Path, rng: random.Random) -> None:
    path = files(root, "JPEGImages")[0]
    Image.new("1", (rng.choice([20000, 30000]), 20000)).save(path, "PNG")  # small file, huge header


def bad_numbers(root: Path, rng: random.Random) -> None:
    path = files(root, rng.choice(["Annotations", "Grasps"]))[0]
    text = path.read_text()
    token = rng.choice(["3.5", "1e999", "nan", "-1e9", "x"])
    if path.suffix == ".xml":
        text = re.sub(r"<index>\d+</index>", f"<index>{token}</index>", text, count=1)
    else:
        first, *rest = text.splitlines()
        fields = first.split()
        fields[rng.choice([0, 8])] = token  # a corner coordinate or the object index
        text = "\n".join([" ".join(fields), *rest]) + "\n"
    path.write_text(text)


def bad_lvmrd_values(root: Path, rng: random.Random) -> None:
    path = files(root, "LVMRD")[0]
    data = json.loads(path.read_text())
    choice = rng.randrange(7)
    if choice == 0:
        data["surface"] = ["yes"] * len(data["surface"])
    elif choice == 1:
        data["collision_free"] = [99]
    elif choice == 2:
        data["image_id"] = "00002"
    elif choice == 3:
        data["descriptions"][0]["subject"] = [1]
    elif choice == 4:
        data["descriptions"][0]["style"] = "poetry"
    elif choice == 5:
        data["scene_graph"]["on"].append([1, 1])
    else:
        data["scene_graph"]["on"] = [[1, float("inf")]]
    path.write_text(json.dumps(data))


def deep_json(root: Path, rng: random.Random) -> None:
    files(root, "LVMRD")[0].write_text("[" * rng.randint(2000, 5000) + "]" * 10)


def unknown_encoding(root: Path, rng: random.Random) -> None:
    path = files(root, "Annotations")[0]
    path.write_text('<?xml version="1.0" encoding="klingon"?>' + path.read_text())


def big_stack(root: Path, rng: random.Random) -> None:
    count = rng.randint(150, 300)
    objects = "".join(f"<object><name>box</name><bndbox><xmin>1</xmin><ymin>1</ymin><xmax>9</xmax><ymax>9</ymax>"
                      f"</bndbox><index>{i}</index><father><num>{i + 1}</num></father></object>" for i in range(count))
    files(root, "Annotations")[0].write_text(f"<annotation><size><width>200</width><height>150</height></size>"
                                             f"{objects}</annotation>")


def disagreeing_files(root: Path, rng: random.Random) -> None:
    """Each file well-formed alone, wrong together: what a hand edit leaves behind."""
    choice = rng.randrange(3)
    if choice == 0:
        split = root / "ImageSets" / "Main"
        shared = (split / "train.txt").read_text().split()[0]
        (split / "test.txt").write_text((split / "test.txt").read_text() + shared + "\n")
    elif choice == 1:
        path = files(root, "LVMRD")[0]
        data = json.loads(path.read_text())
        data["descriptions"][0]["grasp"] = not data["descriptions"][0]["grasp"]
        path.write_text(json.dumps(data))
    else:
        image = files(root, "JPEGImages")[0]
        Image.open(image).save(image, "PNG")  # an image, but not the JPEG the root says


CORRUPTIONS = [truncate, random_bytes, not_a_file, huge_image, bad_numbers, bad_lvmrd_values, deep_json,
               unknown_encoding, big_stack, disagreeing_files]


@pytest.mark.parametrize("corrupt", CORRUPTIONS, ids=lambda c: c.__name__)
@pytest.mark.parametrize("seed", range(3))
def test_every_corruption_is_reported_never_raised(pristine: Path, tmp_path: Path, corrupt, seed: int):
    root = tmp_path / "root"
    shutil.copytree(pristine, root)
    corrupt(root, random.Random(seed))
    start = time.monotonic()
    report = validate_root(root)
    assert time.monotonic() - start < 10
    assert not report.ok, f"{corrupt.__name__} was accepted"
    assert all(str(p).count(": ") >= 2 for p in report.problems)  # file: field: message
