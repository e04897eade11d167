"""Resizing and horizontal flips of an image with its boxes and grasps, written once for every model.

Boxes are (x1, y1, x2, y2) in pixels; a flip mirrors x (a grasp's angle changes sign, and a
sentence's "left" and "right" swap, which the language models do in their own views).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from PIL import Image
from torch import Tensor

from hitlgrasp.data.records import SceneRecord
from hitlgrasp.structures.grasp import Grasp


def flip_boxes(boxes: Tensor, width: float) -> Tensor:
    """(N, 4) boxes as they lie in the horizontally mirrored image of ``width`` pixels."""
    return torch.stack([width - boxes[:, 2], boxes[:, 1], width - boxes[:, 0], boxes[:, 3]], dim=1)


def scale_boxes(boxes: Tensor, sx: float, sy: float) -> Tensor:
    return boxes * boxes.new_tensor([sx, sy, sx, sy])


@dataclass
class SceneView:
    """One record's image at a model's input size, possibly mirrored, with its labels moved to match."""

    image: Tensor  # (3, H, W) in [0, 1]
    object_boxes: Tensor  # (M, 4), in scene object order
    grasps: list[Grasp]  # in scene grasp order
    flipped: bool


def image_tensor(image: Image.Image, width: int, height: int, flip: bool = False) -> Tensor:
    """(3, height, width) float tensor in [0, 1] of an RGB image, resized bilinearly when needed."""
    if image.size != (width, height):
        image = image.resize((width, height), Image.BILINEAR)
    array = np.asarray(image, dtype=np.float32) / 255.0
    if flip:
        array = array[:, ::-1]
    return torch.from_numpy(np.ascontiguousarray(array)).permute(2, 0, 1)


def label_map(labels: np.ndarray, width: int, height: int, flip: bool = False) -> Tensor:
    """(height, width) long tensor of a per-pixel label image, resized by nearest neighbour (labels do not
    blend), mirrored with the image."""
    image = Image.fromarray(labels)
    if image.size != (width, height):
        image = image.resize((width, height), Image.NEAREST)
    array = np.asarray(image, dtype=np.int64)
    return torch.from_numpy(np.ascontiguousarray(array[:, ::-1] if flip else array))


def scene_view(record: SceneRecord, width: int, height: int, flip: bool = False) -> SceneView:
    image = record.load_image()
    sx, sy = width / image.width, height / image.height
    # box arithmetic in double precision, rounded once at the end
    boxes = torch.tensor([o.box for o in record.scene.objects], dtype=torch.float64).reshape(-1, 4)
    grasps = [label.grasp for label in record.scene.grasps]
    if (sx, sy) != (1.0, 1.0):
        boxes = scale_boxes(boxes, sx, sy)
        grasps = [g.scaled(sx, sy) for g in grasps]
    if flip:
        boxes = flip_boxes(boxes, width)
        grasps = [g.mirrored(width) for g in grasps]
    return SceneView(image_tensor(image, width, height, flip), boxes.float(), grasps, flip)
