"""Place, drop and settle 2 to 6 objects so that stacks are common; light and photograph them."""

from __future__ import annotations

import math
import random
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

from hitlgrasp.data.synth import physics
from hitlgrasp.data.synth.camera import Camera, Lighting
from hitlgrasp.data.synth.catalogue import SUPPORTS, Part, make_parts
from hitlgrasp.data.synth.domains import Domain
from hitlgrasp.data.synth.physics import pb
from hitlgrasp.structures.scene import CLASSES

WORKSPACE = (0.11, 0.08)  # half extents of the drop area, metres
STACK_PROBABILITY = 0.6
REPEAT_CLASS_PROBABILITY = 0.15
DROP_STEPS, FINAL_STEPS = 120, 240  # at most; settling stops once everything is still
MIN_DROP_STEPS, MIN_FINAL_STEPS = 24, 48


@dataclass
class PlacedObject:
    name: str
    parts: list[Part]
    body: int


@dataclass
class SimulatedScene:
    client: int
    camera: Camera
    light: Lighting
    table_rgba: tuple[float, float, float, float]
    rgb: np.ndarray
    depth: np.ndarray
    segmentation: np.ndarray
    objects: list[PlacedObject]
    rests_on: set[tuple[int, int]]  # body pairs (upper, lower)


def choose_classes(rng: random.Random) -> list[str]:
    count = rng.randint(2, 6)
    names = rng.sample(CLASSES, count)
    if count >= 2 and rng.random() < REPEAT_CLASS_PROBABILITY:
        names[-1] = names[rng.randrange(count - 1)]
    # supports first more often, so that later objects can land on them: 70% of names sort by
    # "is not a support" (0 or 1), the rest by a uniform number in [0, 1) that lands them anywhere
    names.sort(key=lambda n: (n not in SUPPORTS) if rng.random() < 0.7 else rng.random())
    return names


def _drop_height(client: int, body: int, bottom: float, xy: tuple[float, float], yaw: float) -> None:
    low, _ = physics.aabb(client, body)
    pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=client)
    pb.resetBasePositionAndOrientation(body, [xy[0], xy[1], pos[2] - low[2] + bottom],
                                       pb.getQuaternionFromEuler((0, 0, yaw)), physicsClientId=client)
    # the yaw changes the base orientation; recompute the bottom once more
    low, _ = physics.aabb(client, body)
    pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=client)
    pb.resetBasePositionAndOrientation(body, [pos[0], pos[1], pos[2] - low[2] + bottom], orn,
                                       physicsClientId=client)


def _footprint(client: int, body: int) -> tuple[np.ndarray, float, float]:
    low, high = physics.aabb(client, body)
    centre = (low[:2] + high[:2]) / 2
    radius = float(np.linalg.norm(high[:2] - low[:2]) / 2)
    return centre, radius, float(high[2])


def place_objects(client: int, rng: random.Random, domain: Domain) -> list[PlacedObject]:
    placed: list[PlacedObject] = []
    scale = rng.uniform(*domain.size_scale)
    for name in choose_classes(rng):
        parts = make_parts(name, rng, scale * rng.uniform(0.95, 1.05), rng.uniform(*domain.colour_shift))
        body = physics.build_body(client, parts, ((0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0)))
        yaw = rng.uniform(-math.pi, math.pi)
        xy, bottom = None, 0.002
        _, radius, _ = _footprint(client, body)
        if placed and rng.random() < STACK_PROBABILITY:
            weights = [3.0 if p.name in SUPPORTS else 1.0 for p in placed]
            support = rng.choices(placed, weights)[0]
            centre, s_radius, top = _footprint(client, support.body)
            jitter = 0.35 * s_radius
            xy = (centre[0] + rng.uniform(-jitter, jitter), centre[1] + rng.uniform(-jitter, jitter))
            bottom = top + 0.004
        else:
            for _ in range(30):
                candidate = (rng.uniform(-WORKSPACE[0], WORKSPACE[0]), rng.uniform(-WORKSPACE[1], WORKSPACE[1]))
                clear = all(np.linalg.norm(np.array(candidate) - _footprint(client, p.body)[0])
                            > radius * 0.8 + _footprint(client, p.body)[1] * 0.8 for p in placed)
                xy = candidate
                if clear:
                    break
        _drop_height(client, body, bottom, xy, yaw)
        placed.append(PlacedObject(name, parts, body))
        physics.settle(client, [p.body for p in placed], DROP_STEPS, MIN_DROP_STEPS)
    physics.settle(client, [p.body for p in placed], FINAL_STEPS, MIN_FINAL_STEPS)
    return placed


def table_texture(rng: random.Random, domain: Domain, folder: Path) -> tuple[tuple[float, ...], str | None]:
    colour = rng.choice(domain.table_colours)
    rgba = (*colour, 1.0)
    if domain.table_grain <= 0:
        return rgba, None
    gen = np.random.default_rng(rng.randrange(2**32))
    y = np.linspace(0, 1, 256)[:, None]
    x = np.linspace(0, 1, 256)[None, :]
    grain = np.sin(2 * np.pi * (x * rng.uniform(8, 20) + 0.3 * np.sin(2 * np.pi * y * rng.uniform(1, 3))))
    shade = 1 + domain.table_grain * grain + gen.normal(0, domain.table_grain / 3, (256, 256))
    image = np.clip(np.array(colour)[None, None, :] * shade[:, :, None] * 255, 0, 255).astype(np.uint8)
    path = folder / "table_texture.png"
    Image.fromarray(image).save(path)
    return rgba, str(path)


def random_camera(rng: random.Random, domain: Domain, width: int, height: int) -> Camera:
    return Camera.looking_down(width, height, domain.fov, rng.uniform(*domain.camera_distance),
                               rng.uniform(*domain.camera_pitch), rng.uniform(*domain.camera_yaw),
                               (rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02), 0.0))


def random_light(rng: random.Random, domain: Domain) -> Lighting:
    azimuth, elevation = rng.uniform(0, 2 * math.pi), rng.uniform(math.radians(40), math.radians(80))
    direction = (math.cos(elevation) * math.cos(azimuth), math.cos(elevation) * math.sin(azimuth),
                 math.sin(elevation))
    warmth = rng.uniform(-0.05, 0.05)
    return Lighting(direction, (1.0, 1.0 - abs(warmth), 1.0 - 2 * max(warmth, 0)),
                    rng.uniform(*domain.light_ambient), rng.uniform(*domain.light_diffuse), rng.uniform(0.05, 0.2))


def add_sensor_noise(rgb: np.ndarray, depth: np.ndarray, domain: Domain, rng: random.Random):
    if domain.pixel_noise <= 0 and domain.depth_noise <= 0:
        return rgb, depth
    gen = np.random.default_rng(rng.randrange(2**32))
    noisy = np.clip(rgb.astype(np.float32) + gen.normal(0, domain.pixel_noise, rgb.shape), 0, 255)
    depth = depth + gen.normal(0, domain.depth_noise, depth.shape).astype(np.float32)
    return noisy.astype(np.uint8), depth


def simulate_scene(client: int, rng: random.Random, domain: Domain, width: int, height: int,
                   scratch: Path) -> SimulatedScene:
    """Build one settled scene and photograph it."""
    physics.reset(client)
    table_rgba, texture = table_texture(rng, domain, scratch)
    physics.add_table(client, table_rgba, texture)
    objects = place_objects(client, rng, domain)
    camera = random_camera(rng, domain, width, height)
    light = random_light(rng, domain)
    rgb, depth, seg = camera.render(client, light)
    rgb, depth = add_sensor_noise(rgb, depth, domain, rng)
    contacts = physics.rests_on(client, [o.body for o in objects])
    return SimulatedScene(client, camera, light, table_rgba, rgb, depth, seg, objects, contacts)
