"""Labels from the simulation: boxes from segmentation, the tree from contacts, grasps from geometry."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hitlgrasp.data.synth import physics
from hitlgrasp.data.synth.camera import Camera
from hitlgrasp.data.synth.catalogue import Part
from hitlgrasp.data.synth.scene_builder import SimulatedScene
from hitlgrasp.structures.grasp import Grasp
from hitlgrasp.structures.scene import GraspLabel, Scene, SceneObject, tree_lists_from_pairs

MAX_OPENING = 0.12  # metres a parallel gripper opens to (the paper's Kinova Jaco hand opens wider)
FINGER_MARGIN = 0.012  # opening beyond the object's width
JAW = 0.02  # finger width, metres
GRASP_SPACING = 0.02  # close enough that any grasp along a part lies within a rectangle match of a label
MAX_POSITIONS = 9  # grasp positions along one axis of a part
EDGE_GRASP_WIDTH = 0.024  # a pinch across the rim of a slab too wide to grasp whole
THIN_SLAB = 0.03
ROUND_ANGLES = (0.0, 30.0, 60.0, 90.0, 120.0, 150.0)  # closing directions around round parts
MIN_VISIBLE_PIXELS = 25
UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class GraspCandidate:
    """A top-down antipodal grasp in the world: contact centre, closing direction, object width."""

    centre: np.ndarray
    closing: np.ndarray
    width: float


def _spread(half_length: float, fraction: float) -> np.ndarray:
    """Offsets along a part over the central ``fraction`` of its length, GRASP_SPACING apart
    (wider only on parts long enough to need more than MAX_POSITIONS)."""
    reach = fraction * half_length
    n = int(np.clip(round(2 * reach / GRASP_SPACING) + 1, 1, MAX_POSITIONS))
    return np.zeros(1) if n == 1 else np.linspace(-reach, reach, n)


def _around(centre: np.ndarray, width: float) -> list[GraspCandidate]:
    return [GraspCandidate(centre, np.array([math.cos(a), math.sin(a), 0.0]), width)
            for a in np.radians(ROUND_ANGLES)]


def part_candidates(part: Part, position: np.ndarray, rotation: np.ndarray) -> list[GraspCandidate]:
    """Antipodal grasps on one part whose closing direction is (near) horizontal."""
    out: list[GraspCandidate] = []
    if part.kind == "box":
        half = np.array(part.size)
        vertical = float(np.abs(rotation[2, :]) @ half)
        top = position + UP * vertical
        horizontal = [i for i in range(3) if abs(rotation[2, i]) <= 0.5]
        fits = [i for i in horizontal if 2 * half[i] + FINGER_MARGIN <= MAX_OPENING]
        for i in fits:
            k = min((j for j in range(3) if j != i), key=lambda j: abs(rotation[2, j]))
            for t in _spread(half[k], 0.75):
                out.append(GraspCandidate(top + rotation[:, k] * t, rotation[:, i], 2 * half[i]))
        if not fits and vertical <= THIN_SLAB:  # notebook, paper: pinch the middle of each rim
            for i in horizontal:
                for sign in (-1.0, 1.0):
                    rim = top + rotation[:, i] * sign * (half[i] - EDGE_GRASP_WIDTH / 2)
                    out.append(GraspCandidate(rim, rotation[:, i], EDGE_GRASP_WIDTH))
    elif part.kind in ("cylinder", "capsule"):
        r, length = part.size
        axis = rotation[:, 2]
        if abs(axis[2]) < 0.5:
            closing = np.cross(UP, axis)
            top = position + UP * r
            for t in _spread(length / 2, 0.6):
                out.append(GraspCandidate(top + axis * t, closing, 2 * r))
        elif abs(axis[2]) > 0.8:
            out.extend(_around(position + UP * (length / 2 * abs(axis[2])), 2 * r))
    elif part.kind == "sphere":
        out.extend(_around(position + UP * part.size[0], 2 * part.size[0]))
    return out


def image_grasp(candidate: GraspCandidate, camera: Camera) -> Grasp | None:
    """Project a world grasp into the image as a rectangle, or None when it cannot be drawn."""
    closing = candidate.closing - UP * candidate.closing[2]
    norm = np.linalg.norm(closing)
    if norm < 0.7 or candidate.width + FINGER_MARGIN > MAX_OPENING:
        return None
    closing /= norm
    across = np.cross(UP, closing)
    opening = candidate.width + FINGER_MARGIN
    c = candidate.centre
    pts = camera.project(np.stack([c, c - closing * opening / 2, c + closing * opening / 2,
                                   c - across * JAW / 2, c + across * JAW / 2]))
    edge = pts[2] - pts[1]
    w, h = float(np.hypot(*edge)), float(np.hypot(*(pts[4] - pts[3])))
    if w < 2 or h < 1:
        return None
    theta = math.degrees(math.atan2(-edge[1], edge[0]))
    return Grasp(float(pts[0][0]), float(pts[0][1]), theta, w, h)


def _visible(grasp: Grasp, seg: np.ndarray, body: int) -> bool:
    """The grasp centre shows this object (nothing on it there) and the whole rectangle is in the image."""
    height, width = seg.shape
    corners = grasp.corners()
    if corners.min() < 0 or corners[:, 0].max() >= width or corners[:, 1].max() >= height:
        return False
    u, v = int(grasp.x), int(grasp.y)
    return bool(seg[v, u] == body)


def object_grasps(sim: SimulatedScene, body: int, parts: list[Part]) -> list[Grasp]:
    """Every visible candidate, none dropped: the candidates are GRASP_SPACING apart so that any grasp
    along a part matches a label, which holds only while all of them are kept."""
    grasps = []
    for part, (pos, rot) in zip(parts, physics.part_world_poses(sim.client, body, parts)):
        if not part.graspable:
            continue
        for candidate in part_candidates(part, pos, rot):
            grasp = image_grasp(candidate, sim.camera)
            if grasp is not None and _visible(grasp, sim.segmentation, body):
                grasps.append(grasp)
    return grasps


def annotate(sim: SimulatedScene, image_id: str) -> tuple[Scene, np.ndarray, dict]:
    """(VMRD scene, segmentation by VMRD index, metadata to rebuild the scene exactly)."""
    client = sim.client
    height, width = sim.segmentation.shape
    index_of: dict[int, int] = {}
    boxes: dict[int, tuple[float, float, float, float]] = {}
    for placed in sim.objects:
        ys, xs = np.nonzero(sim.segmentation == placed.body)
        if len(xs) < MIN_VISIBLE_PIXELS:
            continue
        index_of[placed.body] = len(index_of) + 1
        boxes[placed.body] = (float(xs.min()), float(ys.min()), float(xs.max() + 1), float(ys.max() + 1))
    pairs = {(index_of[a], index_of[b]) for a, b in sim.rests_on if a in index_of and b in index_of}
    objects, labels, meta_objects = [], [], []
    index_seg = np.zeros_like(sim.segmentation, dtype=np.uint8)
    for placed in sim.objects:
        pos, orn = physics.object_pose(client, placed.body, placed.parts)
        low, high = physics.aabb(client, placed.body)
        entry = {"class": placed.name, "position": list(pos), "orientation": list(orn),
                 "size": (high - low).tolist(), "parts": [p.to_json() for p in placed.parts],
                 "index": index_of.get(placed.body)}
        meta_objects.append(entry)
        if placed.body not in index_of:
            continue
        index = index_of[placed.body]
        index_seg[sim.segmentation == placed.body] = index
        fathers, children = tree_lists_from_pairs(pairs, index)
        objects.append(SceneObject(index, placed.name, boxes[placed.body], fathers, children))
        for grasp in object_grasps(sim, placed.body, placed.parts):
            labels.append(GraspLabel(grasp, index, "0"))
    scene = Scene(image_id, width, height, objects, labels, f"{image_id}.jpg")
    meta = {
        "image_id": image_id,
        "camera": sim.camera.metadata(),
        "light": {"direction": list(sim.light.direction), "colour": list(sim.light.colour),
                  "ambient": sim.light.ambient, "diffuse": sim.light.diffuse, "specular": sim.light.specular},
        "table_rgba": list(sim.table_rgba),
        "depth_unit_m": 0.001,
        "objects": meta_objects,
    }
    return scene, index_seg, meta
