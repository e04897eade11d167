"""Shared fixtures: the paper's hand-made VMRD example scene (phone on box on notebook, apple beside)
and a pybullet client for the generator tests."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from PIL import Image

WIDTH, HEIGHT = 200, 150

# phone(1) rests on box(2), box rests on notebook(3); apple(4) lies on the table, right of them.
PAPER_EXAMPLE_XML = """<annotation>
  <filename>00001.jpg</filename>
  <size><width>200</width><height>150</height><depth>3</depth></size>
  <object><name>mobile phone</name><bndbox><xmin>31</xmin><ymin>41</ymin><xmax>61</xmax><ymax>61</ymax></bndbox>
    <index>1</index><father><num>2</num></father><children/></object>
  <object><name>Box</name><bndbox><xmin>21</xmin><ymin>31</ymin><xmax>81</xmax><ymax>81</ymax></bndbox>
    <index>2</index><father><num>3</num></father><children><num>1</num></children></object>
  <object><name>notebook</name><bndbox><xmin>11</xmin><ymin>21</ymin><xmax>101</xmax><ymax>111</ymax></bndbox>
    <index>3</index><father/><children><num>2</num></children><difficult>0</difficult></object>
  <object><name>apple</name><bndbox><xmin>141</xmin><ymin>51</ymin><xmax>171</xmax><ymax>81</ymax></bndbox>
    <index>4</index><father/><children/></object>
</annotation>
"""

PAPER_EXAMPLE_GRASPS = """\
36 46 56 46 56 56 36 56 1 0
20 90 40 90 40 100 20 100 3 0
145 60 165 60 165 70 145 70 4 1
"""


def write_vmrd_root(root: Path, xml: str = PAPER_EXAMPLE_XML, grasps: str = PAPER_EXAMPLE_GRASPS,
                    image_id: str = "00001") -> Path:
    for folder in ("Annotations", "Grasps", "JPEGImages", "ImageSets/Main"):
        (root / folder).mkdir(parents=True, exist_ok=True)
    (root / "Annotations" / f"{image_id}.xml").write_text(xml)
    (root / "Grasps" / f"{image_id}.txt").write_text(grasps)
    Image.new("RGB", (WIDTH, HEIGHT), (200, 200, 200)).save(root / "JPEGImages" / f"{image_id}.jpg")
    (root / "ImageSets" / "Main" / "trainval.txt").write_text(f"{image_id}\n")
    return root


@pytest.fixture
def vmrd_root(tmp_path: Path) -> Path:
    return write_vmrd_root(tmp_path / "vmrd")


@pytest.fixture(scope="module")
def client():
    """A headless pybullet client shared by a module's generator tests."""
    from hitlgrasp.data.synth import physics

    cid = physics.connect()
    yield cid
    physics.pb.disconnect(cid)


@pytest.fixture
def two_threads():
    """torch on two threads for the test, the count as it was afterwards."""
    saved = torch.get_num_threads()
    torch.set_num_threads(2)
    yield
    torch.set_num_threads(saved)
