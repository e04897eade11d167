"""Check a VMRD or L-VMRD root: every problem becomes one line naming file and field."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from PIL import Image

from hitlgrasp.data.lvmrd import LvmrdAnnotation, lvmrd_path
from hitlgrasp.data.scene_graph import RELATIONS
from hitlgrasp.data.vmrd import (
    ANNOTATIONS,
    IMAGE_SETS,
    DatasetError,
    Problem,
    grasp_path,
    image_path,
    list_image_ids,
    read_scene,
)
from hitlgrasp.structures.scene import Scene, find_cycle, rests_on_pairs


@dataclass
class ValidationReport:
    images: int = 0
    objects: int = 0
    grasps: int = 0
    descriptions: int = 0
    problems: list[Problem] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems

    def summary(self) -> str:
        return (f"{self.images} images, {self.objects} objects, {self.grasps} grasps, "
                f"{self.descriptions} descriptions")


def _check_image(root: Path, scene: Scene) -> list[Problem]:
    path = image_path(root, scene.image_id)
    if not path.exists():
        return [Problem(str(path), "image", "missing image")]
    try:
        with Image.open(path) as img:
            img.verify()
        with Image.open(path) as img:
            size = img.size
    except (OSError, SyntaxError, ValueError) as err:
        return [Problem(str(path), "image", f"corrupt or unreadable image ({err})")]
    if size != (scene.width, scene.height):
        return [Problem(str(path), "image", f"size {size[0]}x{size[1]} differs from the annotation's "
                                            f"{scene.width}x{scene.height}")]
    return []


def check_scene(root: Path, scene: Scene) -> list[Problem]:
    """Cross-field checks that a parser cannot make alone."""
    xml = str(Path(root) / ANNOTATIONS / f"{scene.image_id}.xml")
    problems = _check_image(root, scene)
    indices = [o.index for o in scene.objects]
    for n, obj in enumerate(scene.objects):
        x1, y1, x2, y2 = obj.box
        if not (0 <= x1 < x2 <= scene.width and 0 <= y1 < y2 <= scene.height):
            problems.append(Problem(xml, f"object[{n}]/bndbox",
                                    f"box {tuple(round(v + 1) for v in obj.box)} outside the "
                                    f"{scene.width}x{scene.height} image or empty"))
        for tag, refs in (("father", obj.fathers), ("children", obj.children)):
            for ref in refs:
                if ref not in indices:
                    problems.append(Problem(xml, f"object[{n}]/{tag}", f"names unknown object index {ref}"))
    for dup in sorted({i for i in indices if indices.count(i) > 1}):
        problems.append(Problem(xml, "object/index", f"index {dup} used twice"))
    cycle = find_cycle(rests_on_pairs(scene.objects))
    if cycle:
        problems.append(Problem(xml, "father/children",
                                f"cycle in the relationship tree: {' -> '.join(map(str, cycle))}"))
    gfile = str(grasp_path(root, scene.image_id))
    for n, label in enumerate(scene.grasps, start=1):
        if label.object_index not in indices:
            problems.append(Problem(gfile, f"line {n}", f"grasp names unknown object index {label.object_index}"))
    return problems


def check_lvmrd(path: Path, scene: Scene) -> tuple[list[Problem], int]:
    """Problems in one L-VMRD JSON file and its number of descriptions."""
    file = str(path)
    try:
        annotation = LvmrdAnnotation.from_json(json.loads(path.read_text()))
    except (OSError, ValueError, KeyError, TypeError) as err:
        return [Problem(file, "json", f"malformed L-VMRD file ({type(err).__name__}: {err})")], 0
    problems = []
    indices = {o.index for o in scene.objects}
    if len(annotation.surface) != len(scene.grasps):
        problems.append(Problem(file, "surface", f"{len(annotation.surface)} labels for {len(scene.grasps)} grasps"))
    for n, d in enumerate(annotation.descriptions):
        if d.subject not in indices or d.object not in indices:
            problems.append(Problem(file, f"descriptions[{n}]", "names an unknown object index"))
        if d.relation not in RELATIONS:
            problems.append(Problem(file, f"descriptions[{n}]/relation", f"unknown relation {d.relation!r}"))
    for pair in (*annotation.graph.on, *annotation.graph.left):
        if not set(pair) <= indices:
            problems.append(Problem(file, "scene_graph", f"pair {list(pair)} names an unknown object index"))
    return problems, len(annotation.descriptions)


def validate_root(root: Path) -> ValidationReport:
    root = Path(root)
    report = ValidationReport()
    if not (root / ANNOTATIONS).is_dir():
        report.problems.append(Problem(str(root), ANNOTATIONS, "folder is missing: not a VMRD root"))
        return report
    ids = list_image_ids(root)
    for image_id in ids:
        try:
            scene = read_scene(root, image_id)
        except DatasetError as err:
            report.problems.extend(err.problems)
            continue
        report.images += 1
        report.objects += len(scene.objects)
        report.grasps += len(scene.grasps)
        report.problems.extend(check_scene(root, scene))
        lvmrd = lvmrd_path(root, image_id)
        if lvmrd.exists():
            problems, count = check_lvmrd(lvmrd, scene)
            report.problems.extend(problems)
            report.descriptions += count
    known = set(ids)
    for split_file in sorted((root / IMAGE_SETS).glob("*.txt")):
        for n, line in enumerate(split_file.read_text().splitlines(), start=1):
            if line.strip() and line.strip() not in known:
                report.problems.append(Problem(str(split_file), f"line {n}", f"unknown image id {line.strip()!r}"))
    return report
