"""Check a VMRD or L-VMRD root: every problem becomes one line naming file and field."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

from hitlgrasp.data.images import ImageError, read_image
from hitlgrasp.data.lvmrd import LVMRD, LvmrdAnnotation, lvmrd_path, read_lvmrd
from hitlgrasp.data.scene_graph import RELATIONS, build_scene_graph, collision_free_objects
from hitlgrasp.data.vmrd import (
    ANNOTATIONS,
    DEPTH,
    IMAGE_SETS,
    MAX_SPLIT_BYTES,
    META,
    SEGMENTATION,
    SPLITS,
    DatasetError,
    Problem,
    grasp_path,
    image_path,
    list_image_ids,
    read_scene,
)
from hitlgrasp.files import UnreadableFile, read_limited_text
from hitlgrasp.structures.scene import Scene, find_cycle, rests_on_pairs

MAX_META_BYTES = 4 << 20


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
    try:
        size = read_image(path, mode=None, formats=("JPEG",)).size
    except ImageError as err:
        return [Problem(str(path), "image", str(err).removeprefix(f"{path}: "))]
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
            for ref in sorted({r for r in refs if list(refs).count(r) > 1}):
                problems.append(Problem(xml, f"object[{n}]/{tag}", f"names object {ref} more than once"))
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
        corners = label.grasp.corners()
        xs, ys = corners[:, 0], corners[:, 1]
        # a rectangle may reach past the border, but not by more than half the image
        if (xs.min() < -scene.width / 2 or xs.max() > 1.5 * scene.width or ys.min() < -scene.height / 2
                or ys.max() > 1.5 * scene.height):
            problems.append(Problem(gfile, f"line {n}", f"grasp rectangle lies far outside the "
                                                        f"{scene.width}x{scene.height} image"))
    return problems


def check_lvmrd(root: Path, scene: Scene) -> tuple[list[Problem], int]:
    """Problems in one L-VMRD JSON file and its number of descriptions: types, then agreement with the scene."""
    path = lvmrd_path(root, scene.image_id)
    file = str(path)
    try:
        annotation = read_lvmrd(root, scene.image_id)
    except ValueError as err:  # UnreadableFile, bad JSON, a wrongly typed field
        return [Problem(file, "json", f"malformed L-VMRD file ({err})")], 0
    problems = []
    indices = {o.index for o in scene.objects}
    if annotation.image_id != scene.image_id:
        problems.append(Problem(file, "image_id", f"{annotation.image_id!r} is another image's id"))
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
        elif pair[0] == pair[1]:
            problems.append(Problem(file, "scene_graph", f"object {pair[0]} is related to itself"))
    if not problems:
        problems += _check_against_tree(file, scene, annotation)
    return problems, len(annotation.descriptions)


def _check_against_tree(file: str, scene: Scene, annotation: LvmrdAnnotation) -> list[Problem]:
    """The stored graph, collision-free objects and descriptions agree with the XML's relationship tree and
    boxes (a hand-edited file that says otherwise would teach and score the models wrong)."""
    problems = []
    graph = build_scene_graph(scene)
    for name, stored, expected in (("on", annotation.graph.on, graph.on), ("left", annotation.graph.left, graph.left)):
        if stored != expected:
            extra, missing = sorted(stored - expected)[:3], sorted(expected - stored)[:3]
            problems.append(Problem(file, f"scene_graph/{name}", f"disagrees with the annotation: pairs "
                                                                 f"{[list(p) for p in extra]} not in it, "
                                                                 f"{[list(p) for p in missing]} missing"))
    free = collision_free_objects(scene, graph)
    if sorted(annotation.collision_free) != free:
        problems.append(Problem(file, "collision_free", f"{sorted(annotation.collision_free)} disagrees with "
                                                        f"the relationship tree, which gives {free}"))
    for n, d in enumerate(annotation.descriptions):
        if not graph.holds(d.subject, d.relation, d.object):
            problems.append(Problem(file, f"descriptions[{n}]", f"says {d.subject} {d.relation} {d.object}, which "
                                                                f"the scene does not show"))
        elif d.grasp != (d.subject in free):
            problems.append(Problem(file, f"descriptions[{n}]/grasp", f"{str(d.grasp).lower()}, but object "
                                    f"{d.subject} is {'' if d.subject in free else 'not '}collision-free"))
    return problems


def check_generated_files(root: Path, scene: Scene) -> list[Problem]:
    """A generated root's depth, segmentation and meta files: present, readable, of the image's size."""
    problems = []
    for folder in (DEPTH, SEGMENTATION):
        path = Path(root) / folder / f"{scene.image_id}.png"
        try:
            size = read_image(path, mode=None, formats=("PNG",)).size
        except ImageError as err:
            problems.append(Problem(str(path), folder.lower(), str(err).removeprefix(f"{path}: ")))
            continue
        if size != (scene.width, scene.height):
            problems.append(Problem(str(path), folder.lower(), f"size {size[0]}x{size[1]} differs from the image's"))
    meta = Path(root) / META / f"{scene.image_id}.json"
    try:
        if not isinstance(json.loads(read_limited_text(meta, MAX_META_BYTES)), dict):
            problems.append(Problem(str(meta), "meta", "not a JSON object"))
    except (UnreadableFile, json.JSONDecodeError, RecursionError) as err:
        problems.append(Problem(str(meta), "meta", f"unreadable ({err})"))
    return problems


def _read_split(path: Path, known: set[str], problems: list[Problem]) -> list[str] | None:
    try:
        lines = read_limited_text(path, MAX_SPLIT_BYTES).splitlines()
    except UnreadableFile as err:
        problems.append(Problem(str(path), "split", "split file is missing" if err.missing else str(err)))
        return None
    ids = []
    for n, line in enumerate(lines, start=1):
        image_id = line.strip()
        if not image_id:
            continue
        if image_id not in known:
            problems.append(Problem(str(path), f"line {n}", f"unknown image id {image_id!r}"))
        elif image_id in ids:
            problems.append(Problem(str(path), f"line {n}", f"image id {image_id!r} listed twice"))
        ids.append(image_id)
    return ids


def check_splits(root: Path, known: set[str], required: bool) -> list[Problem]:
    """Split files name known images, once each, and train, val and test share none (a shared image would
    leak into evaluation); ``required``: an L-VMRD root has all three, as ``data build-lvmrd`` writes them."""
    folder = Path(root) / IMAGE_SETS
    problems: list[Problem] = []
    if os.path.lexists(folder) and not folder.is_dir():
        return [Problem(str(folder), "split", "not a folder")]
    if not folder.is_dir():
        return [Problem(str(folder), "split", "folder is missing (an L-VMRD root has train, val and test)")] \
            if required else []
    names = set(SPLITS) if required else set()
    try:
        names |= {p.stem for p in folder.iterdir() if p.suffix == ".txt"}
    except OSError as err:
        return [Problem(str(folder), "split", f"cannot list ({err.strerror})")]
    splits = {name: _read_split(folder / f"{name}.txt", known, problems) for name in sorted(names)}
    owner: dict[str, str] = {}
    for name in SPLITS:
        for image_id in splits.get(name) or []:
            if owner.setdefault(image_id, name) != name:
                problems.append(Problem(str(folder / f"{name}.txt"), "split",
                                        f"image id {image_id!r} is also in {owner[image_id]}"))
    train, val, trainval = splits.get("train"), splits.get("val"), splits.get("trainval")
    if train is not None and val is not None and trainval is not None and set(trainval) != set(train) | set(val):
        problems.append(Problem(str(folder / "trainval.txt"), "split", "differs from train plus val"))
    return problems


def validate_root(root: Path) -> ValidationReport:
    root = Path(root)
    report = ValidationReport()
    if not (root / ANNOTATIONS).is_dir():
        report.problems.append(Problem(str(root), ANNOTATIONS, "folder is missing: not a VMRD root"))
        return report
    try:
        ids = list_image_ids(root)
    except OSError as err:
        report.problems.append(Problem(str(root / ANNOTATIONS), "folder", f"cannot list ({err.strerror})"))
        return report
    generated = (root / META).is_dir()  # written by `hitlgrasp data generate`, with depth and segmentation
    lvmrd_root = os.path.lexists(root / LVMRD)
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
        if lvmrd_root:  # an L-VMRD root: every image has its record, even one that is a broken link
            problems, count = check_lvmrd(root, scene)
            report.problems.extend(problems)
            report.descriptions += count
        if generated:
            report.problems.extend(check_generated_files(root, scene))
    report.problems.extend(check_splits(root, set(ids), required=lvmrd_root))
    return report
