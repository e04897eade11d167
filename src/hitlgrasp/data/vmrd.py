"""Reader and writer for the VMRD folder layout (see docs/facts.md).

XML boxes are 1-based pixel coordinates; in memory they are 0-based
(x1, y1, x2, y2). Conversion happens here and nowhere else.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from hitlgrasp.structures.grasp import Grasp
from hitlgrasp.structures.scene import GraspLabel, Scene, SceneObject, canonical_class

ANNOTATIONS = "Annotations"
GRASPS = "Grasps"
IMAGES = "JPEGImages"
IMAGE_SETS = Path("ImageSets") / "Main"
SPLITS = ("train", "val", "test")


@dataclass(frozen=True)
class Problem:
    """One thing wrong with a dataset file, printed as ``file: field: message``."""

    file: str
    field: str
    message: str

    def __str__(self) -> str:
        return f"{self.file}: {self.field}: {self.message}"


class DatasetError(Exception):
    """A file that cannot be read; carries every problem found in it."""

    def __init__(self, problems: list[Problem]):
        super().__init__("\n".join(str(p) for p in problems))
        self.problems = problems


def annotation_path(root: Path, image_id: str) -> Path:
    return Path(root) / ANNOTATIONS / f"{image_id}.xml"


def grasp_path(root: Path, image_id: str) -> Path:
    return Path(root) / GRASPS / f"{image_id}.txt"


def image_path(root: Path, image_id: str) -> Path:
    return Path(root) / IMAGES / f"{image_id}.jpg"


def list_image_ids(root: Path, split: str | None = None) -> list[str]:
    """Ids of a split file, or every annotation when ``split`` is None or "all"."""
    root = Path(root)
    if split in (None, "all"):
        return sorted(p.stem for p in (root / ANNOTATIONS).glob("*.xml"))
    split_file = root / IMAGE_SETS / f"{split}.txt"
    if not split_file.exists():
        raise DatasetError([Problem(str(split_file), "split", "split file is missing")])
    return [line.strip() for line in split_file.read_text().splitlines() if line.strip()]


def _number(text: str | None, file: str, field: str, problems: list[Problem]) -> float | None:
    try:
        value = float((text or "").strip())
    except ValueError:
        problems.append(Problem(file, field, f"not a number: {text!r}"))
        return None
    if not math.isfinite(value):
        problems.append(Problem(file, field, f"not a finite number: {text!r}"))
        return None
    return value


def _index_list(node: ET.Element | None, file: str, field: str, problems: list[Problem]) -> tuple[int, ...]:
    if node is None:
        return ()
    values = []
    for num in node.findall("num"):
        value = _number(num.text, file, field, problems)
        if value is not None:
            values.append(int(value))
    return tuple(values)


def parse_annotation(path: Path) -> tuple[str, int, int, list[SceneObject]]:
    """(filename, width, height, objects) of one XML file; DatasetError lists each problem."""
    file = str(path)
    problems: list[Problem] = []
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as err:
        raise DatasetError([Problem(file, "xml", f"malformed XML ({err})")]) from None
    except OSError as err:
        raise DatasetError([Problem(file, "xml", f"cannot read ({err.strerror})")]) from None
    filename = (root.findtext("filename") or "").strip()
    size = root.find("size")
    width = _number(size.findtext("width") if size is not None else None, file, "size/width", problems)
    height = _number(size.findtext("height") if size is not None else None, file, "size/height", problems)
    objects: list[SceneObject] = []
    for n, node in enumerate(root.findall("object")):
        where = f"object[{n}]"
        try:
            name = canonical_class(node.findtext("name") or "")
        except ValueError as err:
            problems.append(Problem(file, f"{where}/name", str(err)))
            continue
        index = _number(node.findtext("index"), file, f"{where}/index", problems)
        box_node = node.find("bndbox")
        if box_node is None:
            problems.append(Problem(file, f"{where}/bndbox", "missing"))
            continue
        coords = [_number(box_node.findtext(k), file, f"{where}/bndbox/{k}", problems)
                  for k in ("xmin", "ymin", "xmax", "ymax")]
        fathers = _index_list(node.find("father"), file, f"{where}/father", problems)
        children = _index_list(node.find("children"), file, f"{where}/children", problems)
        difficult = _number(node.findtext("difficult") or "0", file, f"{where}/difficult", problems)
        if index is None or None in coords or difficult is None:
            continue
        x1, y1, x2, y2 = (c - 1 for c in coords)  # 1-based in the file
        objects.append(SceneObject(int(index), name, (x1, y1, x2, y2), fathers, children, int(difficult)))
    if problems:
        raise DatasetError(problems)
    return filename, int(width), int(height), objects


def parse_grasps(path: Path) -> list[GraspLabel]:
    """Grasp lines ``x1 y1 ... x4 y4 <object index> <token>``; DatasetError lists each bad line."""
    file = str(path)
    problems: list[Problem] = []
    labels: list[GraspLabel] = []
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as err:
        raise DatasetError([Problem(file, "file", f"cannot read ({err})")]) from None
    for n, line in enumerate(lines, start=1):
        fields = line.split()
        if not fields:
            continue
        where = f"line {n}"
        if len(fields) not in (9, 10):
            problems.append(Problem(file, where, f"expected 10 fields, got {len(fields)}"))
            continue
        values = [_number(v, file, f"{where} field {i + 1}", problems) for i, v in enumerate(fields[:9])]
        if None in values:
            continue
        try:
            grasp = Grasp.from_corners([values[0:2], values[2:4], values[4:6], values[6:8]])
        except ValueError as err:
            problems.append(Problem(file, where, str(err)))
            continue
        token = fields[9] if len(fields) == 10 else "0"
        labels.append(GraspLabel(grasp, int(values[8]), token))
    if problems:
        raise DatasetError(problems)
    return labels


def read_scene(root: Path, image_id: str) -> Scene:
    """One VMRD image's annotation and grasps (the image itself is read by the caller)."""
    filename, width, height, objects = parse_annotation(annotation_path(root, image_id))
    gpath = grasp_path(root, image_id)
    grasps = parse_grasps(gpath) if gpath.exists() else []
    return Scene(image_id, width, height, objects, grasps, filename or f"{image_id}.jpg")


def _fmt(value: float) -> str:
    return f"{value:.2f}".rstrip("0").rstrip(".") if value != int(value) else str(int(value))


def annotation_xml(scene: Scene) -> str:
    root = ET.Element("annotation")
    ET.SubElement(root, "filename").text = scene.filename or f"{scene.image_id}.jpg"
    size = ET.SubElement(root, "size")
    ET.SubElement(size, "width").text = str(scene.width)
    ET.SubElement(size, "height").text = str(scene.height)
    ET.SubElement(size, "depth").text = "3"
    for obj in scene.objects:
        node = ET.SubElement(root, "object")
        ET.SubElement(node, "name").text = obj.name
        ET.SubElement(node, "difficult").text = str(obj.difficult)
        box = ET.SubElement(node, "bndbox")
        for key, value in zip(("xmin", "ymin", "xmax", "ymax"), obj.box):
            ET.SubElement(box, key).text = _fmt(value + 1)
        ET.SubElement(node, "index").text = str(obj.index)
        for tag, values in (("father", obj.fathers), ("children", obj.children)):
            parent = ET.SubElement(node, tag)
            for v in values:
                ET.SubElement(parent, "num").text = str(v)
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"


def grasp_lines(scene: Scene) -> str:
    lines = []
    for label in scene.grasps:
        corners = " ".join(f"{v:.2f}" for v in label.grasp.corners().reshape(-1))
        lines.append(f"{corners} {label.object_index} {label.token}")
    return "\n".join(lines) + ("\n" if lines else "")


def write_scene(root: Path, scene: Scene) -> None:
    """Write the annotation XML and grasp file of one scene (the image is written separately)."""
    for folder in (ANNOTATIONS, GRASPS):
        (Path(root) / folder).mkdir(parents=True, exist_ok=True)
    annotation_path(root, scene.image_id).write_text(annotation_xml(scene))
    grasp_path(root, scene.image_id).write_text(grasp_lines(scene))
