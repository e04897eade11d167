"""Reader and writer for the VMRD folder layout (see docs/facts.md).

XML boxes are 1-based pixel coordinates; in memory they are 0-based
(x1, y1, x2, y2). Conversion happens here and nowhere else.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hitlgrasp.files import UnreadableFile, read_limited, read_limited_text
from hitlgrasp.structures.grasp import Grasp
from hitlgrasp.structures.scene import GraspLabel, Scene, SceneObject, canonical_class

ANNOTATIONS = "Annotations"
GRASPS = "Grasps"
IMAGES = "JPEGImages"
IMAGE_SETS = Path("ImageSets") / "Main"
SPLITS = ("train", "val", "test")
DEPTH, SEGMENTATION, META = "Depth", "Segmentation", "Meta"  # generated roots only (docs/lvmrd.md)
MAX_OBJECTS = 100  # VMRD scenes hold a handful; more is a broken file, and the scene graph grows with its square
MAX_ANNOTATION_BYTES = 4 << 20
MAX_GRASP_BYTES = 16 << 20
MAX_SPLIT_BYTES = 16 << 20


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
    try:
        text = read_limited_text(split_file, MAX_SPLIT_BYTES)
    except UnreadableFile as err:
        message = "split file is missing" if err.missing else f"split file: {err}"
        raise DatasetError([Problem(str(split_file), "split", message)]) from None
    return [line.strip() for line in text.splitlines() if line.strip()]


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


def _integer(text: str | None, file: str, field: str, problems: list[Problem]) -> int | None:
    """A whole number ("3", "3.0"); "3.5" is a problem, not 3."""
    value = _number(text, file, field, problems)
    if value is None:
        return None
    if value != int(value):
        problems.append(Problem(file, field, f"not a whole number: {text!r}"))
        return None
    return int(value)


def _index_list(node: ET.Element | None, file: str, field: str, problems: list[Problem]) -> tuple[int, ...]:
    if node is None:
        return ()
    values = []
    for num in node.findall("num"):
        value = _integer(num.text, file, field, problems)
        if value is not None:
            values.append(value)
    return tuple(values)


def parse_annotation(path: Path) -> tuple[str, int, int, list[SceneObject]]:
    """(filename, width, height, objects) of one XML file; DatasetError lists each problem."""
    file = str(path)
    problems: list[Problem] = []
    try:
        root = ET.fromstring(read_limited(path, MAX_ANNOTATION_BYTES))
    except UnreadableFile as err:
        raise DatasetError([Problem(file, "xml", str(err))]) from None
    except (ET.ParseError, ValueError, LookupError, RecursionError) as err:
        raise DatasetError([Problem(file, "xml", f"malformed XML ({type(err).__name__}: {err})")]) from None
    filename = (root.findtext("filename") or "").strip()
    size = root.find("size")
    width = _integer(size.findtext("width") if size is not None else None, file, "size/width", problems)
    height = _integer(size.findtext("height") if size is not None else None, file, "size/height", problems)
    if width is not None and height is not None and not (1 <= width <= 20000 and 1 <= height <= 20000):
        problems.append(Problem(file, "size", f"{width}x{height} is not an image size"))
    objects: list[SceneObject] = []
    nodes = root.findall("object")
    if len(nodes) > MAX_OBJECTS:
        raise DatasetError([Problem(file, "object", f"{len(nodes)} objects; a scene holds at most {MAX_OBJECTS}")])
    for n, node in enumerate(nodes):
        where = f"object[{n}]"
        try:
            name = canonical_class(node.findtext("name") or "")
        except ValueError as err:
            problems.append(Problem(file, f"{where}/name", str(err)))
            continue
        index = _integer(node.findtext("index"), file, f"{where}/index", problems)
        box_node = node.find("bndbox")
        if box_node is None:
            problems.append(Problem(file, f"{where}/bndbox", "missing"))
            continue
        coords = [_number(box_node.findtext(k), file, f"{where}/bndbox/{k}", problems)
                  for k in ("xmin", "ymin", "xmax", "ymax")]
        fathers = _index_list(node.find("father"), file, f"{where}/father", problems)
        children = _index_list(node.find("children"), file, f"{where}/children", problems)
        difficult = _integer(node.findtext("difficult") or "0", file, f"{where}/difficult", problems)
        if index is None or None in coords or difficult is None:
            continue
        x1, y1, x2, y2 = (c - 1 for c in coords)  # 1-based in the file
        objects.append(SceneObject(index, name, (x1, y1, x2, y2), fathers, children, difficult))
    if problems:
        raise DatasetError(problems)
    return filename, width, height, objects


def parse_grasps(path: Path, missing_ok: bool = False) -> list[GraspLabel]:
    """Grasp lines ``x1 y1 ... x4 y4 <object index> <token>``; DatasetError lists each bad line. A missing
    file is no grasps when ``missing_ok`` (VMRD leaves it out for images without any)."""
    file = str(path)
    problems: list[Problem] = []
    labels: list[GraspLabel] = []
    try:
        lines = read_limited_text(path, MAX_GRASP_BYTES).splitlines()
    except UnreadableFile as err:
        if err.missing and missing_ok:
            return []
        raise DatasetError([Problem(file, "file", str(err))]) from None
    for n, line in enumerate(lines, start=1):
        fields = line.split()
        if not fields:
            continue
        where = f"line {n}"
        if len(fields) not in (9, 10):
            problems.append(Problem(file, where, f"expected 10 fields, got {len(fields)}"))
            continue
        values = [_number(v, file, f"{where} field {i + 1}", problems) for i, v in enumerate(fields[:8])]
        values.append(_integer(fields[8], file, f"{where} field 9", problems))
        if None in values:
            continue
        given = [values[0:2], values[2:4], values[4:6], values[6:8]]
        try:
            grasp = Grasp.from_corners(given)
        except ValueError as err:
            problems.append(Problem(file, where, str(err)))
            continue
        off = _rectangle_error(grasp, given)
        if off is not None:
            problems.append(Problem(file, where, off))
            continue
        token = fields[9] if len(fields) == 10 else "0"
        labels.append(GraspLabel(grasp, int(values[8]), token))
    if problems:
        raise DatasetError(problems)
    return labels


def _rectangle_error(grasp: Grasp, given: list[list[float]]) -> str | None:
    """Why four corners are not a rectangle, or None: every corner of the file lies on a corner of the
    rectangle read from p0, p1, p2, within rounding (4 px, or a fifth of the longer side)."""
    # as point sets: the angle is folded to (-90, 90], which may start the rebuilt corners elsewhere
    distances = np.linalg.norm(np.asarray(given)[:, None, :] - grasp.corners()[None, :, :], axis=2)
    off = float(distances.min(axis=1).max())
    tolerance = max(4.0, 0.2 * max(grasp.w, grasp.h))
    return None if off <= tolerance else f"corners do not form a rectangle ({off:.0f} px off)"


def read_scene(root: Path, image_id: str) -> Scene:
    """One VMRD image's annotation and grasps (the image itself is read by the caller)."""
    filename, width, height, objects = parse_annotation(annotation_path(root, image_id))
    grasps = parse_grasps(grasp_path(root, image_id), missing_ok=True)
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
