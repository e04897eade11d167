"""The two rendering domains: ``sim`` (the L-VMRD analogue) and ``real``.

``real`` is a *shifted synthetic domain* standing in for a physical robot's
camera: other table texture, lighting, camera height and angle, sensor noise,
object sizes and colours. It is not real data.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Domain:
    name: str
    table_colours: tuple[tuple[float, float, float], ...]
    table_grain: float  # amplitude of the wood-grain texture, 0 = plain
    camera_distance: tuple[float, float]  # metres from the table centre
    camera_pitch: tuple[float, float]  # degrees of the view axis below the horizontal
    camera_yaw: tuple[float, float]  # degrees around the vertical, 0 = from the front
    fov: float  # vertical field of view, degrees
    light_ambient: tuple[float, float]
    light_diffuse: tuple[float, float]
    pixel_noise: float  # Gaussian sigma on 0..255 values
    depth_noise: float  # Gaussian sigma in metres
    size_scale: tuple[float, float]
    colour_shift: tuple[float, float]


SIM = Domain(
    name="sim",
    table_colours=((0.93, 0.93, 0.91), (0.88, 0.89, 0.9)),
    table_grain=0.0,
    camera_distance=(0.45, 0.52),
    camera_pitch=(58.0, 68.0),
    camera_yaw=(-12.0, 12.0),
    fov=48.0,
    light_ambient=(0.55, 0.7),
    light_diffuse=(0.35, 0.5),
    pixel_noise=0.0,
    depth_noise=0.0,
    size_scale=(0.92, 1.08),
    colour_shift=(0.0, 0.0),
)

REAL = Domain(
    name="real",
    table_colours=((0.62, 0.45, 0.3), (0.7, 0.55, 0.38), (0.45, 0.47, 0.5)),
    table_grain=0.08,
    camera_distance=(0.5, 0.6),
    camera_pitch=(48.0, 58.0),
    camera_yaw=(-25.0, 25.0),
    fov=44.0,
    light_ambient=(0.4, 0.6),
    light_diffuse=(0.45, 0.65),
    pixel_noise=6.0,
    depth_noise=0.003,
    size_scale=(1.0, 1.15),
    colour_shift=(-0.08, 0.08),
)

DOMAINS = {d.name: d for d in (SIM, REAL)}
