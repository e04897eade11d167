"""The grasp detector's view of scene records: image, grasp targets and objects as tensors."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import torch
from torch.utils.data import Dataset

from hitlgrasp.data.records import SceneRecord, SceneRecords
from hitlgrasp.data.transforms import scene_view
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
    flipped: bool = False  # the mirror image of the scene (a training copy)

    def class_name(self, position: int) -> str:
        """Class of the object at ``position`` (into object_*)."""
        return self.scene.object(int(self.object_index[position])).name

    def positions_with_grasps(self) -> list[int]:
        """Positions (into object_*) of the objects that have at least one ground-truth grasp."""
        with_grasps = set(self.targets["object"].tolist())
        return [p for p in range(len(self.object_index)) if int(self.object_index[p]) in with_grasps]

    def free_positions_with_grasps(self) -> list[int]:
        """Positions of the collision-free objects with grasps: what a task may designate as the target."""
        return [p for p in self.positions_with_grasps() if self.collision_free[p]]


def grasp_targets(grasps: list[Grasp], surface: list[bool], objects: list[int]) -> dict[str, torch.Tensor]:
    boxes = torch.tensor([g.axis_aligned_box() for g in grasps], dtype=torch.float32).reshape(-1, 4)
    return {
        "boxes": boxes,
        "angles": torch.tensor([g.theta for g in grasps], dtype=torch.float32),
        "classes": torch.tensor([angle_class(g.theta) for g in grasps], dtype=torch.long),
        "surface": torch.tensor(surface, dtype=torch.float32),
        "object": torch.tensor(objects, dtype=torch.long),
    }


def grasp_sample(record: SceneRecord, width: int, height: int, flip: bool = False) -> GraspSample:
    view = scene_view(record, width, height, flip)
    scene = record.scene
    return GraspSample(
        image_id=record.image_id,
        image=view.image,
        targets=grasp_targets(view.grasps, record.lvmrd.surface, [label.object_index for label in scene.grasps]),
        object_boxes=view.object_boxes,
        object_index=torch.tensor([o.index for o in scene.objects], dtype=torch.long),
        collision_free=torch.tensor([record.is_collision_free(o.index) for o in scene.objects], dtype=torch.bool),
        grasps=view.grasps,
        scene=scene,
        flipped=flip,
    )


class GraspDataset(Dataset):
    """One item per image; ``flip`` adds horizontal flips (angles change sign) for training."""

    def __init__(self, root: Path, split: str | None, width: int, height: int, flip: bool = False):
        self.records = SceneRecords(root, split)
        self.root, self.width, self.height, self.flip = self.records.root, width, height, flip

    @property
    def ids(self) -> list[str]:
        return self.records.ids

    def __len__(self) -> int:
        return len(self.records) * (2 if self.flip else 1)

    def __getitem__(self, item: int) -> GraspSample:
        record = self.records[item % len(self.records)]
        return grasp_sample(record, self.width, self.height, item >= len(self.records))
