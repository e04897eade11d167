"""Torch view of an L-VMRD root for the grasp detector: image, grasp targets, objects."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from PIL import Image
from torch.utils.data import Dataset

from hitlgrasp.data.lvmrd import read_lvmrd
from hitlgrasp.data.vmrd import image_path, list_image_ids, read_scene
from hitlgrasp.structures.grasp import Grasp, angle_class
from hitlgrasp.structures.scene import Scene


@dataclass
class GraspSample:
    image_id: str
    image: torch.Tensor  # (3, H, W) in [0, 1]
    targets: dict[str, torch.Tensor]  # boxes, angles, classes, surface, object
    object_boxes: torch.Tensor  # (M, 4)
    object_index: torch.Tensor  # (M,)
    collision_free: torch.Tensor  # (M,) bool
    grasps: list[Grasp]  # ground truth, in the same order as targets
    scene: Scene

    def class_name(self, position: int) -> str:
        """Class of the object at ``position`` (into object_*)."""
        return self.scene.object(int(self.object_index[position])).name

    def positions_with_grasps(self) -> list[int]:
        """Positions (into object_*) of the objects that have at least one ground-truth grasp."""
        with_grasps = set(self.targets["object"].tolist())
        return [p for p in range(len(self.object_index)) if int(self.object_index[p]) in with_grasps]


def grasp_targets(grasps: list[Grasp], surface: list[bool], objects: list[int]) -> dict[str, torch.Tensor]:
    boxes = torch.tensor([g.axis_aligned_box() for g in grasps], dtype=torch.float32).reshape(-1, 4)
    return {
        "boxes": boxes,
        "angles": torch.tensor([g.theta for g in grasps], dtype=torch.float32),
        "classes": torch.tensor([angle_class(g.theta) for g in grasps], dtype=torch.long),
        "surface": torch.tensor(surface, dtype=torch.float32),
        "object": torch.tensor(objects, dtype=torch.long),
    }


def _scale_grasp(grasp: Grasp, sx: float, sy: float) -> Grasp:
    return Grasp.from_corners(grasp.corners() * np.array([sx, sy]))


def _flip_grasp(grasp: Grasp, width: int) -> Grasp:
    return Grasp(width - grasp.x, grasp.y, -grasp.theta, grasp.w, grasp.h)


class GraspDataset(Dataset):
    """One item per image; ``flip`` adds horizontal flips (angles change sign) for training."""

    def __init__(self, root: Path, split: str | None, width: int, height: int, flip: bool = False):
        self.root, self.width, self.height, self.flip = Path(root), width, height, flip
        self.ids = list_image_ids(self.root, split)
        self._scenes: dict[str, tuple[Scene, list[bool], list[int]]] = {}

    def __len__(self) -> int:
        return len(self.ids) * (2 if self.flip else 1)

    def _labels(self, image_id: str) -> tuple[Scene, list[bool], list[int]]:
        if image_id not in self._scenes:
            scene = read_scene(self.root, image_id)
            lvmrd = read_lvmrd(self.root, image_id)
            self._scenes[image_id] = (scene, lvmrd.surface, lvmrd.collision_free)
        return self._scenes[image_id]

    def __getitem__(self, item: int) -> GraspSample:
        image_id = self.ids[item % len(self.ids)]
        flipped = item >= len(self.ids)
        scene, surface, free = self._labels(image_id)
        with Image.open(image_path(self.root, image_id)) as img:
            img = img.convert("RGB")
            sx, sy = self.width / img.width, self.height / img.height
            if (img.width, img.height) != (self.width, self.height):
                img = img.resize((self.width, self.height), Image.BILINEAR)
            array = np.asarray(img, dtype=np.float32) / 255.0
        grasps = [label.grasp for label in scene.grasps]
        if (sx, sy) != (1.0, 1.0):
            grasps = [_scale_grasp(g, sx, sy) for g in grasps]
        boxes = [(o.box[0] * sx, o.box[1] * sy, o.box[2] * sx, o.box[3] * sy) for o in scene.objects]
        if flipped:
            array = array[:, ::-1]
            grasps = [_flip_grasp(g, self.width) for g in grasps]
            boxes = [(self.width - x2, y1, self.width - x1, y2) for x1, y1, x2, y2 in boxes]
        image = torch.from_numpy(np.ascontiguousarray(array)).permute(2, 0, 1)
        return GraspSample(
            image_id=image_id,
            image=image,
            targets=grasp_targets(grasps, surface, [label.object_index for label in scene.grasps]),
            object_boxes=torch.tensor(boxes, dtype=torch.float32).reshape(-1, 4),
            object_index=torch.tensor([o.index for o in scene.objects], dtype=torch.long),
            collision_free=torch.tensor([o.index in free for o in scene.objects], dtype=torch.bool),
            grasps=grasps,
            scene=scene,
        )


def collate(samples: list[GraspSample]) -> list[GraspSample]:
    return samples
