"""Configuration of the grasp detector: one JSON file per trained model."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

from hitlgrasp.configuration import dataclass_from_json

TRAIN_K = ("free", "any")


@dataclass
class GraspDetectorConfig:
    """``use_k`` selects K-GPN (conditioned on a grounded box) or End2End MultiGrasp."""

    backbone: str = "compact"  # compact | resnet50 | resnet101
    backbone_weights: str | None = None  # a local file; nothing is fetched
    width: int = 320
    height: int = 240
    channels: tuple[int, ...] = (24, 48, 96)
    use_k: bool = True
    surface_head: bool = True
    # grasp boxes at 320x240: sqrt(w*h) 12..29 px, h/w 0.2..0.9 (5th to 95th percentile of generated scenes)
    anchor_sizes: tuple[int, ...] = (11, 15, 20, 27, 36)
    anchor_ratios: tuple[float, ...] = (0.25, 0.45, 0.8)
    roi_context: float = 1.2  # pool a square of this many times the box's longer side
    roi_sampling: int = 2  # RoIAlign points per bin and axis; its CPU backward costs in proportion to their square
    rpn_batch_per_image: int = 256
    rpn_pre_nms_train: int = 1000
    rpn_post_nms_train: int = 300
    rpn_pre_nms_test: int = 400
    rpn_post_nms_test: int = 100
    rpn_nms: float = 0.7
    object_context: int = 0  # K-GPN only: width of the pooled embedding of the whole box k (0: none)
    context_layers: int = 1  # fully connected layers that mix a region with k's embedding and its place in k
    object_class_loss: float = 0.0  # weight of an auxiliary loss that names k's class from that embedding
    colour_jitter: float = 0.0  # training only: random brightness, contrast and saturation, up to this fraction
    validation_images: int | None = 100  # val images scored after each epoch to keep "best" (None: all)
    train_k: str = "free"  # the k drawn in training: a collision-free object with grasps, or "any" with grasps
    roi_positives: int = 128
    roi_negatives: int = 128
    roi_hard_negatives: int = 0  # of those, how many are the best-scoring negatives (online hard example mining)
    roi_size: int = 7
    head_dim: int = 256
    detections_per_image: int = 20
    flip_test: bool = False  # average each region over the image and its mirror image (twice the head's work)
    output_nms: float = 0.3
    tiou_threshold: float = 0.5
    iou_threshold: float = 0.5
    extra: dict = field(default_factory=dict)  # free-form notes carried with a trained model

    def __post_init__(self) -> None:
        if self.train_k not in TRAIN_K:
            raise ValueError(f"train_k must be one of {TRAIN_K}, got {self.train_k!r}")
        if self.context_layers < 1:
            raise ValueError(f"context_layers must be at least 1, got {self.context_layers}")

    def to_json(self) -> dict:
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict) -> GraspDetectorConfig:
        return dataclass_from_json(cls, data, "grasp detector config keys")

    @classmethod
    def load(cls, path: Path) -> GraspDetectorConfig:
        return cls.from_json(json.loads(Path(path).read_text()))
