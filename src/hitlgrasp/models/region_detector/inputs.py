"""One input vector per detected region, for the models that read regions (the captioner, the scene graph).

Each region is its detector feature vector, its box geometry (the paper's box features) and, as an option,
its detected class (one-hot times its score).
"""

from __future__ import annotations

import torch
from torch import Tensor

from hitlgrasp.models.region_detector.model import Regions
from hitlgrasp.structures.scene import CLASSES

BOX_FEATURES = 7  # x1, y1, x2, y2, width, height (fractions of the image) and area (of the image)


def input_size(feature_dim: int, class_features: bool) -> int:
    return feature_dim + BOX_FEATURES + (len(CLASSES) if class_features else 0)


def box_columns(input_dim: int, class_features: bool) -> slice:
    """Where a region input vector of ``input_dim`` holds its box's x1, y1, x2, y2 (fractions of the image)."""
    start = input_dim - BOX_FEATURES - (len(CLASSES) if class_features else 0)
    if start < 0:
        raise ValueError(f"a region input of {input_dim} values has no room for its box and class features")
    return slice(start, start + 4)


def region_inputs(regions: Regions, width: int, height: int, class_features: bool) -> Tensor:
    """(N, input_size) float tensor: feature, box geometry in [0, 1] of a ``width`` x ``height`` image, class."""
    boxes = regions.boxes.float() / torch.tensor([width, height, width, height], dtype=torch.float32)
    size = (boxes[:, 2:] - boxes[:, :2]).clamp(min=0)
    parts = [regions.features.float(), boxes, size, (size[:, 0] * size[:, 1])[:, None]]
    if class_features:
        onehot = torch.zeros(len(boxes), len(CLASSES))
        onehot[torch.arange(len(boxes)), regions.labels.long()] = regions.scores.float()
        parts.append(onehot)
    return torch.cat(parts, 1)
