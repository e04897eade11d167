"""Each pixel's object or class from a generated root's segmentation maps, for the training-only dense losses."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np
import torch

from hitlgrasp.data.images import ImageError, read_image
from hitlgrasp.data.records import SceneRecord
from hitlgrasp.data.transforms import label_map
from hitlgrasp.data.vmrd import DEPTH, SEGMENTATION, DatasetError, Problem
from hitlgrasp.structures.scene import CLASSES


def instance_map(record: SceneRecord, width: int, height: int, flip: bool = False) -> torch.Tensor:
    """Each pixel's VMRD object index (0: the table); ImageError if unreadable."""
    return label_map(_segmentation(record), width, height, flip)


def depth_map(record: SceneRecord, width: int, height: int, flip: bool = False) -> torch.Tensor:
    """(1, height, width) each pixel's distance from the camera in millimetres (a generated root's Depth/)."""
    depth = np.asarray(read_image(Path(record.root) / DEPTH / f"{record.image_id}.png", mode=None)).astype(np.int32)
    return label_map(depth, width, height, flip).float()[None]


def _segmentation(record: SceneRecord) -> np.ndarray:
    return np.asarray(read_image(Path(record.root) / SEGMENTATION / f"{record.image_id}.png", mode=None))


def class_map(record: SceneRecord, width: int, height: int, flip: bool = False) -> torch.Tensor:
    """Each pixel's class id + 1 (0: no object) from the segmentation by VMRD index; ImageError if unreadable."""
    segmentation = _segmentation(record)
    lookup = np.zeros(256, dtype=np.uint8)
    for obj in record.scene.objects:
        if 0 < obj.index < 256:
            lookup[obj.index] = CLASSES.index(obj.name) + 1
    return label_map(lookup[segmentation], width, height, flip)


def check_class_maps(records: Iterable[SceneRecord], width: int, height: int, depth: bool = False,
                     needed_by: str = "the dense class loss") -> None:
    """Read every segmentation map (and with ``depth`` every depth map) now, so that a missing or broken one stops
    training before its first step; DatasetError lists them."""
    problems = []
    for record in records:
        for folder, read in [(SEGMENTATION, class_map)] + ([(DEPTH, depth_map)] if depth else []):
            try:
                read(record, width, height)
            except ImageError as err:
                problems.append(Problem(str(Path(record.root) / folder / f"{record.image_id}.png"),
                                        folder.lower(), f"{err} ({needed_by} needs a generated root)"))
    if problems:
        raise DatasetError(problems)
