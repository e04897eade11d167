"""A pinhole camera looking down at the table: rendering through pybullet and exact projection."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as pb

NEAR, FAR = 0.05, 3.0


@dataclass(frozen=True)
class Lighting:
    direction: tuple[float, float, float]
    colour: tuple[float, float, float]
    ambient: float
    diffuse: float
    specular: float


@dataclass(frozen=True)
class Camera:
    width: int
    height: int
    fov: float  # vertical, degrees
    eye: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)

    @classmethod
    def looking_down(cls, width: int, height: int, fov: float, distance: float, pitch: float, yaw: float,
                     target: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> Camera:
        """Eye ``distance`` from ``target``, ``pitch`` degrees below the horizontal, ``yaw`` from the front."""
        p, y = math.radians(pitch), math.radians(yaw)
        eye = (target[0] + distance * math.cos(p) * math.sin(y),
               target[1] - distance * math.cos(p) * math.cos(y),
               target[2] + distance * math.sin(p))
        return cls(width, height, fov, eye, target)

    def view_matrix(self) -> list[float]:
        return list(pb.computeViewMatrix(self.eye, self.target, self.up))

    def projection_matrix(self) -> list[float]:
        return list(pb.computeProjectionMatrixFOV(self.fov, self.width / self.height, NEAR, FAR))

    def world_to_camera(self) -> np.ndarray:
        """4x4 OpenGL extrinsics (camera looks along -z, y up)."""
        return np.array(self.view_matrix()).reshape(4, 4).T

    def intrinsics(self) -> dict[str, float]:
        fy = (self.height / 2) / math.tan(math.radians(self.fov) / 2)
        return {"fx": fy, "fy": fy, "cx": self.width / 2, "cy": self.height / 2,
                "width": self.width, "height": self.height}

    def project(self, points: np.ndarray) -> np.ndarray:
        """World points (N, 3) to pixel coordinates (N, 2), image y down."""
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        cam = (self.world_to_camera() @ np.c_[pts, np.ones(len(pts))].T).T
        k = self.intrinsics()
        depth = -cam[:, 2]
        u = k["cx"] + k["fx"] * cam[:, 0] / depth
        v = k["cy"] - k["fy"] * cam[:, 1] / depth
        return np.stack([u, v], axis=1)

    def metadata(self) -> dict:
        return {"intrinsics": self.intrinsics(), "eye": list(self.eye), "target": list(self.target),
                "up": list(self.up), "fov": self.fov, "world_to_camera": self.world_to_camera().tolist(),
                "near": NEAR, "far": FAR}

    def render(self, client: int, light: Lighting) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """RGB (H, W, 3) uint8, metric depth (H, W) float32 and body-id segmentation (H, W) int32."""
        _, _, rgba, depth_buffer, seg = pb.getCameraImage(
            self.width, self.height, self.view_matrix(), self.projection_matrix(),
            renderer=pb.ER_TINY_RENDERER, shadow=1, lightDirection=list(light.direction),
            lightColor=list(light.colour), lightAmbientCoeff=light.ambient, lightDiffuseCoeff=light.diffuse,
            lightSpecularCoeff=light.specular, physicsClientId=client)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(self.height, self.width, 4)[:, :, :3]
        buffer = np.asarray(depth_buffer, dtype=np.float64).reshape(self.height, self.width)
        depth = (FAR * NEAR / (FAR - (FAR - NEAR) * buffer)).astype(np.float32)
        return rgb, depth, np.asarray(seg, dtype=np.int32).reshape(self.height, self.width)
