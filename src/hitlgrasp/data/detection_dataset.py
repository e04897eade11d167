"""The region detector's view of scene records: an image and every object's box and class."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import torch
from torch.utils.data import Dataset

from hitlgrasp.data.class_maps import check_class_maps, class_map
from hitlgrasp.data.records import SceneRecords
from hitlgrasp.data.transforms import scene_view
from hitlgrasp.structures.scene import CLASSES


@dataclass
class DetectionSample:
    image_id: str
    image: torch.Tensor  # (3, H, W) in [0, 1]
    boxes: torch.Tensor  # (M, 4) at the model's input size
    classes: torch.Tensor  # (M,) class ids into CLASSES
    # training only, from a generated root's Segmentation/: (H, W) class id + 1 per pixel, 0 the table
    class_map: torch.Tensor | None = None

    @property
    def targets(self) -> dict[str, torch.Tensor]:
        """What torchvision's detectors train on: labels are class id + 1, 0 being the background."""
        return {"boxes": self.boxes, "labels": self.classes + 1}


class DetectionDataset(Dataset):
    """One item per image; ``flip`` adds mirrored copies for training; ``class_maps`` adds each pixel's
    class (training only)."""

    def __init__(self, root: Path, split: str | None, width: int, height: int, flip: bool = False,
                 class_maps: bool = False):
        self.records = SceneRecords(root, split)
        self.width, self.height, self.flip, self.class_maps = width, height, flip, class_maps

    def check_class_maps(self) -> None:
        """Stop before the first step if a segmentation map is missing or broken (DatasetError)."""
        check_class_maps(self.records, self.width, self.height)

    def __len__(self) -> int:
        return len(self.records) * (2 if self.flip else 1)

    def __getitem__(self, item: int) -> DetectionSample:
        record = self.records[item % len(self.records)]
        flip = item >= len(self.records)
        view = scene_view(record, self.width, self.height, flip)
        classes = torch.tensor([CLASSES.index(o.name) for o in record.scene.objects], dtype=torch.long)
        dense = class_map(record, self.width, self.height, flip) if self.class_maps else None
        return DetectionSample(record.image_id, view.image, view.object_boxes, classes, dense)
