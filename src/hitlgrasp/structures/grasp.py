"""Grasp rectangles: the one place where the angle convention lives.

Convention (see docs/facts.md): pixel coordinates with image y pointing down; a grasp
is (x, y, theta, w, h) with (x, y) the centre, ``w`` the gripper opening (the
length of edge p0->p1), ``h`` the jaw size (edge p1->p2) and ``theta`` the angle
of edge p0->p1 in degrees, counter-clockwise from the image x axis (so the
sign of dy is flipped), folded into (-90, 90].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from shapely.geometry import Polygon

NUM_ANGLE_CLASSES = 19  # class 0 = "not a grasp", classes 1..18 = 10 degree bins
ANGLE_BIN_DEG = 10.0
JACCARD_THRESHOLD = 0.25
ANGLE_THRESHOLD_DEG = 30.0


def fold_angle(theta: float) -> float:
    """Fold an angle in degrees into (-90, 90]; a rectangle is symmetric under 180 degrees."""
    folded = math.fmod(theta, 180.0)
    if folded <= -90.0:
        folded += 180.0
    elif folded > 90.0:
        folded -= 180.0
    return folded


def angle_class(theta: float) -> int:
    """MultiGrasp orientation class (1..18) of an angle in degrees.

    Reference code computes ``round((theta + 90) / 10) + 1``, which yields 1..19
    with 1 and 19 both vertical; we fold 19 onto 1 so that every class decodes
    to a distinct angle and the round trip is exact.
    """
    bin_index = int(math.floor((fold_angle(theta) + 90.0) / ANGLE_BIN_DEG + 0.5))
    return bin_index % (NUM_ANGLE_CLASSES - 1) + 1


def angle_from_class(cls: int) -> float:
    """Angle in degrees, folded into (-90, 90], of an orientation class 1..18."""
    if not 1 <= cls < NUM_ANGLE_CLASSES:
        raise ValueError(f"orientation class must be in 1..{NUM_ANGLE_CLASSES - 1}, got {cls}")
    return fold_angle(ANGLE_BIN_DEG * (cls - 1) - 90.0)


def angle_difference(a: float, b: float) -> float:
    """Smallest difference between two rectangle angles, in [0, 90], modulo 180 degrees."""
    d = abs(a - b) % 180.0
    return min(d, 180.0 - d)


@dataclass(frozen=True)
class Grasp:
    """An oriented grasp rectangle in image pixels (see the module docstring)."""

    x: float
    y: float
    theta: float
    w: float
    h: float

    def __post_init__(self) -> None:
        values = (self.x, self.y, self.theta, self.w, self.h)
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"grasp values must be finite, got {values}")
        if self.w <= 0 or self.h <= 0:
            raise ValueError(f"grasp width and height must be positive, got w={self.w}, h={self.h}")
        object.__setattr__(self, "theta", fold_angle(self.theta))

    @classmethod
    def from_corners(cls, corners: np.ndarray | list) -> Grasp:
        """Build from the 4 VMRD corners p0..p3 (shape (4, 2)), going round the rectangle."""
        pts = np.asarray(corners, dtype=float).reshape(4, 2)
        centre = (pts[0] + pts[2]) / 2.0
        edge_w = pts[1] - pts[0]
        w = float(np.hypot(*edge_w))
        h = float(np.hypot(*(pts[2] - pts[1])))
        theta = math.degrees(math.atan2(-edge_w[1], edge_w[0]))
        return cls(float(centre[0]), float(centre[1]), theta, w, h)

    def corners(self) -> np.ndarray:
        """The 4 corners p0..p3, shape (4, 2); p0->p1 is the opening edge, p1->p2 the jaw edge."""
        rad = math.radians(self.theta)
        along = np.array([math.cos(rad), -math.sin(rad)])  # image y points down
        across = np.array([math.sin(rad), math.cos(rad)])  # along rotated 90 degrees clockwise on screen
        c = np.array([self.x, self.y])
        p0 = c - along * self.w / 2 - across * self.h / 2
        p1 = p0 + along * self.w
        p2 = p1 + across * self.h
        p3 = p0 + across * self.h
        return np.stack([p0, p1, p2, p3])

    def scaled(self, sx: float, sy: float) -> Grasp:
        """The same rectangle in an image resized by (sx, sy); a non-uniform scale turns it."""
        return Grasp.from_corners(self.corners() * np.array([sx, sy]))

    def mirrored(self, width: float) -> Grasp:
        """The same rectangle in the horizontally mirrored image of ``width`` pixels (the angle changes sign)."""
        return Grasp(width - self.x, self.y, -self.theta, self.w, self.h)

    def axis_aligned_box(self) -> tuple[float, float, float, float]:
        """The box MultiGrasp regresses: [cx - w/2, cy - h/2, cx + w/2, cy + h/2]; the class gives the rotation."""
        return (self.x - self.w / 2, self.y - self.h / 2, self.x + self.w / 2, self.y + self.h / 2)

    @classmethod
    def from_axis_aligned(cls, box: tuple[float, float, float, float] | np.ndarray, theta: float) -> Grasp:
        """Inverse of :meth:`axis_aligned_box` given the decoded orientation."""
        x1, y1, x2, y2 = (float(v) for v in box)
        return cls((x1 + x2) / 2, (y1 + y2) / 2, theta, max(x2 - x1, 1e-6), max(y2 - y1, 1e-6))

    def polygon(self) -> Polygon:
        return Polygon(self.corners())

    def jaccard(self, other: Grasp) -> float:
        """Exact rotated-rectangle intersection over union."""
        a, b = self.polygon(), other.polygon()
        inter = a.intersection(b).area
        union = a.area + b.area - inter
        return float(inter / union) if union > 0 else 0.0


def is_correct_grasp(pred: Grasp, truth: Grasp) -> bool:
    """Rectangle metric: Jaccard > 0.25 and angle difference < 30 degrees (modulo 180)."""
    if angle_difference(pred.theta, truth.theta) >= ANGLE_THRESHOLD_DEG:
        return False
    return pred.jaccard(truth) > JACCARD_THRESHOLD


def matches_any(pred: Grasp, truths: list[Grasp]) -> bool:
    """True when ``pred`` is correct against at least one ground-truth grasp."""
    return any(is_correct_grasp(pred, t) for t in truths)
