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
from hitlgrasp.files import atomic_write_text
from hitlgrasp.language.grammar import human_phrasing, robot_phrasings
from hitlgrasp.structures.scene import Scene

LVMRD = "LVMRD"
SCHEMA_VERSION = 1
HUMAN_PHRASINGS_PER_FACT = 2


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
    def from_json(cls, data: dict) -> LvmrdAnnotation:
        graph = data["scene_graph"]
        return cls(
            image_id=str(data["image_id"]),
            graph=SceneGraph(
                frozenset((int(a), int(b)) for a, b in graph["on"]),
                frozenset((int(a), int(b)) for a, b in graph["left"]),
            ),
            collision_free=[int(i) for i in data["collision_free"]],
            surface=[bool(s) for s in data["surface"]],
            descriptions=[Description(**d) for d in data["descriptions"]],
        )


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


def read_lvmrd(root: Path, image_id: str) -> LvmrdAnnotation:
    return LvmrdAnnotation.from_json(json.loads(lvmrd_path(root, image_id).read_text()))
