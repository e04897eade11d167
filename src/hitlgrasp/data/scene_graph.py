"""The full L-VMRD scene graph and the surface attribute (paper Section 2, Appendix A.1)."""

from __future__ import annotations

from dataclasses import dataclass

from hitlgrasp.structures.scene import Scene, rests_on_pairs

RELATIONS = ("on", "under", "left", "right")
INVERSE = {"on": "under", "under": "on", "left": "right", "right": "left"}


@dataclass(frozen=True)
class SceneGraph:
    """Pairwise relations: ``on`` is (upper, lower) closed transitively; ``left`` is (a, b) with a left of b."""

    on: frozenset[tuple[int, int]]
    left: frozenset[tuple[int, int]]

    def holds(self, subject: int, relation: str, obj: int) -> bool:
        if relation == "on":
            return (subject, obj) in self.on
        if relation == "under":
            return (obj, subject) in self.on
        if relation == "left":
            return (subject, obj) in self.left
        if relation == "right":
            return (obj, subject) in self.left
        raise ValueError(f"unknown relation {relation!r}")

    def covered(self) -> set[int]:
        """Objects with something resting on them, directly or through others."""
        return {lower for _, lower in self.on}

    def stack_depth(self, index: int) -> int:
        """Number of objects in the tallest stack ending at ``index`` from below (1 = on the table)."""
        return 1 + len({lower for upper, lower in self.on if upper == index})


def transitive_closure(pairs: set[tuple[int, int]]) -> set[tuple[int, int]]:
    """``pairs`` plus (a, d) for every d reachable from a != d: a search from each object, so the time grows
    with objects x pairs, not with a power of the stack's height."""
    below: dict[int, list[int]] = {}
    for upper, lower in pairs:
        below.setdefault(upper, []).append(lower)
    closed = set(pairs)
    for start in below:
        seen, todo = set(), list(below[start])
        while todo:
            node = todo.pop()
            if node in seen:
                continue
            seen.add(node)
            todo.extend(below.get(node, ()))
        closed.update((start, d) for d in seen if d != start)
    return closed


def build_scene_graph(scene: Scene) -> SceneGraph:
    """"on" from the relationship tree closed transitively; left/right from box centres for unstacked pairs."""
    on = transitive_closure(rests_on_pairs(scene.objects))
    left: set[tuple[int, int]] = set()
    objects = sorted(scene.objects, key=lambda o: o.index)
    for i, a in enumerate(objects):
        for b in objects[i + 1:]:
            if (a.index, b.index) in on or (b.index, a.index) in on:
                continue
            ax, bx = a.centre[0], b.centre[0]
            if ax < bx:
                left.add((a.index, b.index))
            elif bx < ax:
                left.add((b.index, a.index))
    return SceneGraph(frozenset(on), frozenset(left))


def collision_free_objects(scene: Scene, graph: SceneGraph) -> list[int]:
    """Objects nothing rests on: the ones the robot may pick without disturbing others."""
    covered = graph.covered()
    return sorted(o.index for o in scene.objects if o.index not in covered)


def grasp_surface(scene: Scene, graph: SceneGraph) -> list[bool]:
    """Per grasp label: True when nothing rests on the grasped object."""
    covered = graph.covered()
    return [label.object_index not in covered for label in scene.grasps]
