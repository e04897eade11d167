"""A second look at each detected region: a small CNN that names its class from its own pixels and size.

The Faster R-CNN box head names a region from a 7x7 RoIAlign of a 64-channel pyramid, and on generated
scenes it confuses classes that differ in shape details and metric size (a watch for pliers, a box for
a towel). This classifier sees a square crop of the region at its own resolution plus the region's size
in pixels, and its class replaces the box head's (the R-CNN idea of classifying a region's own crop,
Girshick et al. 2014, on top of Faster R-CNN's proposals). It trains after the detector, on jittered
ground-truth boxes and on background boxes that overlap no object enough.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn
from torchvision.ops import box_iou

from hitlgrasp.models.fast_inference import FastInference
from hitlgrasp.models.region_detector.config import CropClassifierConfig
from hitlgrasp.models.threaded_roi_align import roi_align
from hitlgrasp.structures.scene import CLASSES

REFERENCE_SIZE = 50.0  # pixels; the size features are log(width / this), log(height / this)
POSITIVE_IOU, NEGATIVE_IOU = 0.5, 0.3  # a training box names its object above this, the background below


def square_boxes(boxes: Tensor, margin: float) -> Tensor:
    """Square boxes around each box's centre, ``margin`` times its longer side, so that a crop keeps the
    object's aspect ratio."""
    centre = (boxes[:, :2] + boxes[:, 2:]) / 2
    half = (boxes[:, 2:] - boxes[:, :2]).clamp(min=1.0).amax(1, keepdim=True) * margin / 2
    return torch.cat([centre - half, centre + half], 1)


def size_features(boxes: Tensor) -> Tensor:
    sizes = (boxes[:, 2:] - boxes[:, :2]).clamp(min=1.0)
    return torch.log(sizes / REFERENCE_SIZE)


def conv_stage(inputs: int, outputs: int, convolutions: int) -> nn.Sequential:
    """``convolutions`` 3x3 convolutions with batch norm and leaky ReLU, then a 2x2 max pool."""
    layers: list[nn.Module] = []
    for k in range(convolutions):
        layers += [nn.Conv2d(inputs if k == 0 else outputs, outputs, 3, padding=1, bias=False),
                   nn.BatchNorm2d(outputs), nn.LeakyReLU(0.1)]
    return nn.Sequential(*layers, nn.MaxPool2d(2))


class CropClassifier(nn.Module):
    """Logits over the background (0) and the 31 classes (class id + 1) for boxes of normalised images."""

    def __init__(self, config: CropClassifierConfig):
        super().__init__()
        self.config = config
        stages, inputs = [], 3
        for k, outputs in enumerate(config.channels):
            stages.append(conv_stage(inputs, outputs, 1 if k == 0 else 2))
            inputs = outputs
        self.body = nn.Sequential(*stages)
        self.head = nn.Sequential(nn.Linear(inputs + 2, config.hidden), nn.ReLU(), nn.Dropout(config.dropout),
                                  nn.Linear(config.hidden, len(CLASSES) + 1))
        self._inference_body = FastInference(self.body)  # folded and channels-last in eval mode

    def forward(self, images: Tensor, boxes: list[Tensor], flip: Tensor | None = None) -> Tensor:
        """(sum of boxes, 32) logits; ``images`` (B, 3, H, W) as the detector normalises them, ``boxes`` one
        (N_b, 4) tensor per image in its pixels; ``flip`` (N,) mirrors those crops (training)."""
        if sum(len(b) for b in boxes) == 0:
            return images.new_zeros(0, len(CLASSES) + 1)
        squares = [square_boxes(b.float(), self.config.margin) for b in boxes]
        size = self.config.size
        crops = roi_align(images, squares, (size, size), spatial_scale=1.0, sampling_ratio=2, aligned=True)
        if flip is not None:
            crops = torch.where(flip[:, None, None, None], crops.flip(-1), crops)
        pooled = self._inference_body(crops).mean((2, 3))
        return self.head(torch.cat([pooled, size_features(torch.cat(boxes).float())], 1))


def _jittered(boxes: Tensor, spread: float, generator: torch.Generator) -> Tensor:
    centre = (boxes[:, :2] + boxes[:, 2:]) / 2
    size = (boxes[:, 2:] - boxes[:, :2]).clamp(min=1.0)
    centre = centre + size * spread * torch.randn(size.shape, generator=generator)
    size = size * torch.exp(spread * torch.randn(size.shape, generator=generator))
    return torch.cat([centre - size / 2, centre + size / 2], 1)


def training_boxes(truth: Tensor, classes: Tensor, config: CropClassifierConfig, generator: torch.Generator
                   ) -> tuple[Tensor, Tensor]:
    """Boxes to learn from in one image and their targets (class id + 1, or 0 for the background): a tight
    and a loose jittered copy of every object's box, named by the object each overlaps most (IoU >= 0.5),
    background below 0.3 and left out between, so that the classifier also learns to turn down the
    detector's badly placed boxes."""
    if len(truth) == 0:
        return truth.new_zeros(0, 4), classes.new_zeros(0)
    boxes = torch.cat([_jittered(truth, config.jitter, generator), _jittered(truth, config.loose_jitter, generator)])
    overlap = box_iou(boxes, truth.float())
    best, which = overlap.max(1)
    targets = torch.where(best >= POSITIVE_IOU, classes[which] + 1, torch.zeros_like(which))
    keep = (best >= POSITIVE_IOU) | (best < NEGATIVE_IOU)
    return boxes[keep], targets[keep]
