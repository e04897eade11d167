"""Scene objects, grasp labels and the VMRD relationship tree.

The direction of the relationship tree lives in :func:`rests_on_pairs` and
nowhere else: flip :data:`CHILDREN_REST_ON_PARENT` if a dataset turns out to use
the other convention.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hitlgrasp.structures.grasp import Grasp

# The 31 VMRD classes in reference-code order (index 0 would be background).
CLASSES: tuple[str, ...] = (
    "box", "banana", "notebook", "screwdriver", "toothpaste", "apple", "stapler",
    "mobile phone", "bottle", "pen", "mouse", "umbrella", "remote controller",
    "cans", "tape", "knife", "wrench", "cup", "charger", "badminton", "wallet",
    "wrist developer", "glasses", "pliers", "headset", "toothbrush", "card",
    "paper", "towel", "shaver", "watch",
)  # fmt: skip
_CLASS_LOOKUP = {name.replace(" ", ""): name for name in CLASSES}

# VMRD: an object's <children> rest on it; its <father> entries are what it rests on.
CHILDREN_REST_ON_PARENT = True

Box = tuple[float, float, float, float]


def canonical_class(name: str) -> str:
    """Map a VMRD class spelling ("Mobile Phone", "mobilephone") to our name; ValueError if unknown."""
    key = name.strip().lower().replace(" ", "").replace("_", "")
    if key not in _CLASS_LOOKUP:
        raise ValueError(f"unknown class {name!r}")
    return _CLASS_LOOKUP[key]


@dataclass(frozen=True)
class SceneObject:
    """One object on the table: its VMRD index, class name and box (x1, y1, x2, y2) in pixels."""

    index: int
    name: str
    box: Box
    fathers: tuple[int, ...] = ()
    children: tuple[int, ...] = ()
    difficult: int = 0

    @property
    def centre(self) -> tuple[float, float]:
        x1, y1, x2, y2 = self.box
        return ((x1 + x2) / 2.0, (y1 + y2) / 2.0)


@dataclass(frozen=True)
class GraspLabel:
    """A ground-truth grasp of one object; ``token`` is VMRD's unverified tenth field, kept verbatim."""

    grasp: Grasp
    object_index: int
    token: str = "0"


@dataclass
class Scene:
    """One annotated image: objects, their grasps and the relationship tree."""

    image_id: str
    width: int
    height: int
    objects: list[SceneObject]
    grasps: list[GraspLabel] = field(default_factory=list)
    filename: str = ""

    def object(self, index: int) -> SceneObject:
        for obj in self.objects:
            if obj.index == index:
                return obj
        raise KeyError(f"no object with index {index} in image {self.image_id}")

    def grasps_of(self, index: int) -> list[Grasp]:
        return [g.grasp for g in self.grasps if g.object_index == index]


def rests_on_pairs(objects: list[SceneObject]) -> set[tuple[int, int]]:
    """Direct contacts (upper, lower) from the relationship tree: ``upper`` rests on ``lower``.

    Both the <father> and <children> lists are read, so an annotation that
    fills only one side still gives the same edges.
    """
    pairs: set[tuple[int, int]] = set()
    for obj in objects:
        for child in obj.children:
            pairs.add((child, obj.index) if CHILDREN_REST_ON_PARENT else (obj.index, child))
        for father in obj.fathers:
            pairs.add((obj.index, father) if CHILDREN_REST_ON_PARENT else (father, obj.index))
    return pairs


def tree_lists_from_pairs(pairs: set[tuple[int, int]], index: int) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """Inverse of :func:`rests_on_pairs` for one object: its (fathers, children) lists."""
    below = tuple(sorted(lower for upper, lower in pairs if upper == index))
    above = tuple(sorted(upper for upper, lower in pairs if lower == index))
    return (below, above) if CHILDREN_REST_ON_PARENT else (above, below)


def find_cycle(pairs: set[tuple[int, int]]) -> list[int] | None:
    """A cycle in the rests-on graph (list of indices) or None; a physical stack has none."""
    graph: dict[int, list[int]] = {}
    for upper, lower in pairs:
        graph.setdefault(upper, []).append(lower)
    state: dict[int, int] = {}  # 1 = on the path, 2 = done
    for start in sorted(graph):
        if start in state:
            continue
        # depth first without recursion, so that a stack of thousands of objects cannot overflow Python's
        path, branches = [start], [iter(graph.get(start, []))]
        state[start] = 1
        while branches:
            nxt = next(branches[-1], None)
            if nxt is None:
                state[path.pop()] = 2
                branches.pop()
            elif state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            elif nxt not in state:
                state[nxt] = 1
                path.append(nxt)
                branches.append(iter(graph.get(nxt, [])))
    return None
