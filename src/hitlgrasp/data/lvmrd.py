"""The L-VMRD extension of one image: scene graph, surface labels and descriptions.

Stored as ``LVMRD/<id>.json`` beside the VMRD folders; the schema is in
``docs/lvmrd.md``.
"""

from __future__ import annotations

import json
import random
from dataclasses import asdict, dataclass, field
from pathlib import Path

from hitlgrasp.data.scene_graph import (
    SceneGraph,
    build_scene_graph,
    collision_free_objects,
    grasp_surface,
)
from hitlgrasp.files import atomic_write_text, read_limited_text
from hitlgrasp.language.grammar import human_phrasing, robot_phrasings
from hitlgrasp.structures.scene import Scene

LVMRD = "LVMRD"
SCHEMA_VERSION = 1
HUMAN_PHRASINGS_PER_FACT = 2
TOP_KEYS = {"version", "image_id", "scene_graph", "collision_free", "surface", "descriptions"}


@dataclass(frozen=True)
class Description:
    """One sentence about an ordered object pair; ``grasp`` is True when its subject is collision-free."""

    subject: int
    relation: str
    object: int
    text: str
    style: str = "robot"
    grasp: bool = False


@dataclass
class LvmrdAnnotation:
    image_id: str
    graph: SceneGraph
    collision_free: list[int]
    surface: list[bool]
    descriptions: list[Description] = field(default_factory=list)

    def grasp_descriptions(self, style: str = "robot") -> list[Description]:
        return [d for d in self.descriptions if d.grasp and d.style == style]

    def to_json(self) -> dict:
        return {
            "version": SCHEMA_VERSION,
            "image_id": self.image_id,
            "scene_graph": {
                "on": sorted([list(p) for p in self.graph.on]),
                "left": sorted([list(p) for p in self.graph.left]),
            },
            "collision_free": self.collision_free,
            "surface": self.surface,
            "descriptions": [asdict(d) for d in self.descriptions],
        }

    @classmethod
    def from_json(cls, data: object) -> LvmrdAnnotation:
        """Strict: every field of the JSON type the schema (docs/lvmrd.md) says; ValueError names the field."""
        top = _field(data, dict, "file")
        unknown = set(top) - TOP_KEYS
        if unknown:
            raise ValueError(f"unknown keys {', '.join(sorted(map(str, unknown)))}")
        if top.get("version", SCHEMA_VERSION) != SCHEMA_VERSION or type(top.get("version", 1)) is not int:
            raise ValueError(f"version: {top.get('version')!r} is not schema version {SCHEMA_VERSION}")
        graph = _field(top.get("scene_graph"), dict, "scene_graph")
        if set(graph) - {"on", "left"}:
            raise ValueError(f"scene_graph: unknown keys {', '.join(sorted(map(str, set(graph) - {'on', 'left'})))}"
                             " (only on and left are stored)")
        free = _field(top.get("collision_free"), list, "collision_free")
        surface = _field(top.get("surface"), list, "surface")
        descriptions = _field(top.get("descriptions"), list, "descriptions")
        return cls(
            image_id=_field(top.get("image_id"), str, "image_id"),
            graph=SceneGraph(_pairs(graph.get("on"), "scene_graph/on"), _pairs(graph.get("left"), "scene_graph/left")),
            collision_free=[_index(i, "collision_free") for i in free],
            surface=[_field(v, bool, "surface") for v in surface],
            descriptions=[_description(d, n) for n, d in enumerate(descriptions)],
        )


STYLES = ("robot", "human")


def _field(value: object, kind: type, where: str):
    """``value`` when it is of JSON type ``kind`` (a bool is not an int here); ValueError naming ``where``."""
    if not isinstance(value, kind) or (kind is not bool and isinstance(value, bool)):
        shown = json.dumps(value)[:40] if _jsonable(value) else repr(value)[:40]
        raise ValueError(f"{where}: expected {kind.__name__}, got {shown}")
    return value


def _jsonable(value: object) -> bool:
    try:
        json.dumps(value)
    except (TypeError, ValueError):
        return False
    return True


def _index(value: object, where: str) -> int:
    return _field(value, int, where)


def _pairs(value: object, where: str) -> frozenset[tuple[int, int]]:
    pairs = []
    for pair in _field(value, list, where):
        if not isinstance(pair, list) or len(pair) != 2:
            raise ValueError(f"{where}: expected pairs [a, b] of object indices")
        pairs.append((_index(pair[0], where), _index(pair[1], where)))
    return frozenset(pairs)


def _description(value: object, n: int) -> Description:
    where = f"descriptions[{n}]"
    d = _field(value, dict, where)
    unknown = set(d) - {"subject", "relation", "object", "text", "style", "grasp"}
    if unknown:
        raise ValueError(f"{where}: unknown keys {', '.join(sorted(unknown))}")
    style = _field(d.get("style"), str, f"{where}/style")
    if style not in STYLES:
        raise ValueError(f"{where}/style: unknown style {style!r}")
    return Description(_index(d.get("subject"), f"{where}/subject"),
                       _field(d.get("relation"), str, f"{where}/relation"),
                       _index(d.get("object"), f"{where}/object"), _field(d.get("text"), str, f"{where}/text"),
                       style, _field(d.get("grasp"), bool, f"{where}/grasp"))


def ordered_facts(scene: Scene, graph: SceneGraph) -> list[tuple[int, str, int]]:
    """Stacking facts first (on, then under), then left/right for unstacked pairs."""
    facts: list[tuple[int, str, int]] = []
    for upper, lower in sorted(graph.on):
        facts.append((upper, "on", lower))
        facts.append((lower, "under", upper))
    for a, b in sorted(graph.left):
        facts.append((a, "left", b))
        facts.append((b, "right", a))
    return facts


def describe(scene: Scene, graph: SceneGraph, free: list[int], seed: int) -> list[Description]:
    """Every robot phrasing of every fact, plus seeded human phrasings."""
    rng = random.Random(f"{seed}-{scene.image_id}")
    names = {o.index: o.name for o in scene.objects}
    out: list[Description] = []
    for subject, relation, obj in ordered_facts(scene, graph):
        grasp = subject in free
        for text in robot_phrasings(names[subject], relation, names[obj]):
            out.append(Description(subject, relation, obj, text, "robot", grasp))
        for _ in range(HUMAN_PHRASINGS_PER_FACT):
            text = human_phrasing(names[subject], relation, names[obj], rng)
            out.append(Description(subject, relation, obj, text, "human", grasp))
    return out


def build_lvmrd(scene: Scene, seed: int = 0) -> LvmrdAnnotation:
    """The full L-VMRD record of one VMRD scene."""
    graph = build_scene_graph(scene)
    free = collision_free_objects(scene, graph)
    return LvmrdAnnotation(
        image_id=scene.image_id,
        graph=graph,
        collision_free=free,
        surface=grasp_surface(scene, graph),
        descriptions=describe(scene, graph, free, seed),
    )


def lvmrd_path(root: Path, image_id: str) -> Path:
    """Where the L-VMRD record of one image lives in a root."""
    return Path(root) / LVMRD / f"{image_id}.json"


def write_lvmrd(annotation: LvmrdAnnotation, root: Path) -> Path:
    """Written atomically: the generator takes the file's presence to mean the scene is complete."""
    return atomic_write_text(lvmrd_path(root, annotation.image_id), json.dumps(annotation.to_json(), indent=1))


MAX_LVMRD_BYTES = 32 << 20


def read_lvmrd(root: Path, image_id: str) -> LvmrdAnnotation:
    """ValueError (UnreadableFile among them) names what is wrong with the file."""
    text = read_limited_text(lvmrd_path(root, image_id), MAX_LVMRD_BYTES)
    try:
        data = json.loads(text)
    except RecursionError:
        raise ValueError("JSON nested too deeply") from None
    return LvmrdAnnotation.from_json(data)
