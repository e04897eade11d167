"""Each pixel's class from a generated root's segmentation maps, for the training-only dense class loss."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np
import torch

from hitlgrasp.data.images import ImageError, read_image
from hitlgrasp.data.records import SceneRecord
from hitlgrasp.data.transforms import label_map
from hitlgrasp.data.vmrd import SEGMENTATION, DatasetError, Problem
from hitlgrasp.structures.scene import CLASSES


def class_map(record: SceneRecord, width: int, height: int, flip: bool = False) -> torch.Tensor:
    """Each pixel's class id + 1 (0: no object) from the segmentation by VMRD index; ImageError if unreadable."""
    segmentation = np.asarray(read_image(Path(record.root) / SEGMENTATION / f"{record.image_id}.png", mode=None))
    lookup = np.zeros(256, dtype=np.uint8)
    for obj in record.scene.objects:
        if 0 < obj.index < 256:
            lookup[obj.index] = CLASSES.index(obj.name) + 1
    return label_map(lookup[segmentation], width, height, flip)


def check_class_maps(records: Iterable[SceneRecord], width: int, height: int) -> None:
    """Read every segmentation map now, so that a missing or broken one stops training before its first
    step; DatasetError lists them."""
    problems = []
    for record in records:
        try:
            class_map(record, width, height)
        except ImageError as err:
            problems.append(Problem(str(Path(record.root) / SEGMENTATION / f"{record.image_id}.png"),
                                    "segmentation", f"{err} (the dense class loss needs a generated root)"))
    if problems:
        raise DatasetError(problems)
