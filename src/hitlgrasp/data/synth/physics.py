"""pybullet world: the table, objects built from catalogue parts, settling and contacts."""

from __future__ import annotations

import contextlib
import ctypes
import math
import os

import numpy as np

from hitlgrasp.data.synth.catalogue import Part


@contextlib.contextmanager
def _quiet_stdout():
    """pybullet prints its build banner from C on import; keep our command output clean."""
    fd = os.dup(1)
    with open(os.devnull, "w") as devnull:
        os.dup2(devnull.fileno(), 1)
        try:
            yield
        finally:
            ctypes.CDLL(None).fflush(None)  # flush C's buffer while it still points at devnull
            os.dup2(fd, 1)
            os.close(fd)


with _quiet_stdout():
    import pybullet as pb

TABLE_HALF = (0.5, 0.5, 0.02)
DENSITY = 400.0  # kg/m^3: light household objects
TIME_STEP = 1.0 / 240.0

Pose = tuple[tuple[float, float, float], tuple[float, float, float, float]]


def connect() -> int:
    return pb.connect(pb.DIRECT)


def reset(client: int) -> None:
    pb.resetSimulation(physicsClientId=client)
    pb.setGravity(0, 0, -9.81, physicsClientId=client)
    pb.setTimeStep(TIME_STEP, physicsClientId=client)
    pb.setPhysicsEngineParameter(deterministicOverlappingPairs=1, physicsClientId=client)


def add_table(client: int, rgba: tuple[float, float, float, float], texture_file: str | None) -> int:
    col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=TABLE_HALF, physicsClientId=client)
    vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=TABLE_HALF, rgbaColor=rgba, physicsClientId=client)
    table = pb.createMultiBody(0, col, vis, [0, 0, -TABLE_HALF[2]], physicsClientId=client)
    pb.changeDynamics(table, -1, lateralFriction=0.9, physicsClientId=client)
    if texture_file:
        texture = pb.loadTexture(texture_file, physicsClientId=client)
        pb.changeVisualShape(table, -1, textureUniqueId=texture, rgbaColor=[1, 1, 1, 1], physicsClientId=client)
    return table


def _shape(client: int, part: Part) -> tuple[int, int]:
    colour = list(part.rgba)
    if part.kind == "box":
        col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=part.size, physicsClientId=client)
        vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=part.size, rgbaColor=colour, physicsClientId=client)
    elif part.kind == "sphere":
        col = pb.createCollisionShape(pb.GEOM_SPHERE, radius=part.size[0], physicsClientId=client)
        vis = pb.createVisualShape(pb.GEOM_SPHERE, radius=part.size[0], rgbaColor=colour, physicsClientId=client)
    elif part.kind in ("cylinder", "capsule"):
        geom = pb.GEOM_CYLINDER if part.kind == "cylinder" else pb.GEOM_CAPSULE
        r, length = part.size
        col = pb.createCollisionShape(geom, radius=r, height=length, physicsClientId=client)
        vis = pb.createVisualShape(geom, radius=r, length=length, rgbaColor=colour, physicsClientId=client)
    else:
        raise ValueError(f"unknown part kind {part.kind!r}")
    return col, vis


def part_volume(part: Part) -> float:
    if part.kind == "box":
        return 8 * part.size[0] * part.size[1] * part.size[2]
    if part.kind == "sphere":
        return 4 / 3 * math.pi * part.size[0] ** 3
    r, length = part.size
    return math.pi * r * r * length + (4 / 3 * math.pi * r ** 3 if part.kind == "capsule" else 0.0)


def build_body(client: int, parts: list[Part], pose: Pose) -> int:
    """One rigid body: part 0 is the base, the others hang from it on fixed joints."""
    shapes = [_shape(client, p) for p in parts]
    local = [(p.position, pb.getQuaternionFromEuler(p.euler)) for p in parts]
    base_world = pb.multiplyTransforms(pose[0], pose[1], *local[0])
    inv_base = pb.invertTransform(*local[0])
    rel = [pb.multiplyTransforms(inv_base[0], inv_base[1], *lp) for lp in local[1:]]
    n = len(parts) - 1
    body = pb.createMultiBody(
        baseMass=max(DENSITY * part_volume(parts[0]), 0.005),
        baseCollisionShapeIndex=shapes[0][0], baseVisualShapeIndex=shapes[0][1],
        basePosition=base_world[0], baseOrientation=base_world[1],
        linkMasses=[max(DENSITY * part_volume(p), 0.002) for p in parts[1:]],
        linkCollisionShapeIndices=[s[0] for s in shapes[1:]], linkVisualShapeIndices=[s[1] for s in shapes[1:]],
        linkPositions=[r[0] for r in rel], linkOrientations=[r[1] for r in rel],
        linkInertialFramePositions=[(0, 0, 0)] * n, linkInertialFrameOrientations=[(0, 0, 0, 1)] * n,
        linkParentIndices=[0] * n, linkJointTypes=[pb.JOINT_FIXED] * n, linkJointAxis=[(0, 0, 1)] * n,
        physicsClientId=client)
    for link in range(-1, n):
        pb.changeDynamics(body, link, lateralFriction=0.8, spinningFriction=0.002, rollingFriction=0.0005,
                          restitution=0.05, physicsClientId=client)
    return body


def object_pose(client: int, body: int, parts: list[Part]) -> Pose:
    """The object frame (in which parts are given) in world coordinates."""
    base = pb.getBasePositionAndOrientation(body, physicsClientId=client)
    inv = pb.invertTransform(parts[0].position, pb.getQuaternionFromEuler(parts[0].euler))
    pos, orn = pb.multiplyTransforms(base[0], base[1], *inv)
    return tuple(pos), tuple(orn)


def part_world_poses(client: int, body: int, parts: list[Part]) -> list[tuple[np.ndarray, np.ndarray]]:
    """(position, 3x3 rotation) of every part in the world."""
    frame = object_pose(client, body, parts)
    poses = []
    for part in parts:
        pos, orn = pb.multiplyTransforms(frame[0], frame[1], part.position, pb.getQuaternionFromEuler(part.euler))
        poses.append((np.array(pos), np.array(pb.getMatrixFromQuaternion(orn)).reshape(3, 3)))
    return poses


def aabb(client: int, body: int) -> tuple[np.ndarray, np.ndarray]:
    lows, highs = [], []
    for link in range(-1, pb.getNumJoints(body, physicsClientId=client)):
        lo, hi = pb.getAABB(body, link, physicsClientId=client)
        lows.append(lo)
        highs.append(hi)
    return np.min(lows, axis=0), np.max(highs, axis=0)


REST_SPEED = 0.004  # m/s: below this (and REST_SPIN) a body counts as settled
REST_SPIN = 0.05  # rad/s
REST_CHECK_EVERY = 12


def at_rest(client: int, bodies: list[int]) -> bool:
    for body in bodies:
        linear, angular = pb.getBaseVelocity(body, physicsClientId=client)
        if np.linalg.norm(linear) > REST_SPEED or np.linalg.norm(angular) > REST_SPIN:
            return False
    return True


def settle(client: int, bodies: list[int], max_steps: int, min_steps: int = 0) -> int:
    """Step until every body is at rest (or ``max_steps``); physics is most of a scene's cost, and a
    dropped object is usually still after a fraction of the worst case. Returns the steps taken."""
    steps = 0
    while steps < max_steps:
        chunk = min(REST_CHECK_EVERY, max_steps - steps)
        for _ in range(chunk):
            pb.stepSimulation(physicsClientId=client)
        steps += chunk
        if steps >= min_steps and at_rest(client, bodies):
            break
    return steps


def rests_on(client: int, bodies: list[int]) -> set[tuple[int, int]]:
    """(upper, lower) body pairs in contact where ``upper`` is held up by ``lower``."""
    pairs = set()
    for i, a in enumerate(bodies):
        for b in bodies[i + 1:]:
            contacts = pb.getContactPoints(a, b, physicsClientId=client)
            if not contacts:
                continue
            normal_z = float(np.mean([c[7][2] for c in contacts]))  # contact normal on b, pointing to a
            if normal_z > 0.35:
                pairs.add((a, b))
            elif normal_z < -0.35:
                pairs.add((b, a))
    return pairs
