"""Configuration of the region detector (torchvision Faster R-CNN, compact Darknet + FPN, from scratch)."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from hitlgrasp.config import RunConfig, Section
from hitlgrasp.engine.settings import TrainSettings

Count = Annotated[int, Field(ge=1)]
Size = Annotated[int, Field(ge=32, le=4096)]
Unit = Annotated[float, Field(ge=0, le=1)]


class RegionDetectorConfig(Section):
    """Boxes, classes, scores and one feature vector per region, for the 31 classes."""

    width: Size = 320
    height: Size = 240
    channels: Annotated[tuple[Count, ...], Field(min_length=5, max_length=5)] = (16, 32, 64, 128, 256)
    blocks: Annotated[tuple[Count, ...], Field(min_length=5, max_length=5)] = (1, 1, 1, 1, 1)
    pyramid: Count = 64  # channels of the feature pyramid at strides 8, 16 and 32
    # anchor sizes (pixels at the input size) per stride, smallest stride first; ratios shared
    anchor_sizes: Annotated[tuple[tuple[Count, ...], ...], Field(min_length=3, max_length=3)] = (
        (16, 24), (32, 48), (64, 96))
    aspect_ratios: Annotated[tuple[Annotated[float, Field(gt=0)], ...], Field(min_length=1)] = (0.5, 1.0, 2.0)
    feature_dim: Count = 256  # the per-region vector (the box head's representation)
    rpn_post_nms_train: Count = 600
    rpn_post_nms_test: Count = 300
    rois_per_image: Count = 128
    score_threshold: Unit = 0.05
    nms_threshold: Unit = 0.5
    detections_per_image: Count = 30
    # a training-only 1x1 head naming every pyramid cell's class (train.class_map_weight)
    dense_class_head: bool = False


class RegionDetectorTrainSettings(TrainSettings):
    validation_images: Count | None = 150
    # weight of the dense class loss from a generated root's segmentation maps (needs
    # model.dense_class_head; 0: none)
    class_map_weight: Annotated[float, Field(ge=0)] = 0.0


class RegionDetectorEvalSettings(Section):
    iou: Annotated[float, Field(gt=0, le=1)] = 0.5


class RegionDetectorRunConfig(RunConfig):
    model: RegionDetectorConfig = RegionDetectorConfig()
    train: RegionDetectorTrainSettings = RegionDetectorTrainSettings()
    eval: RegionDetectorEvalSettings = RegionDetectorEvalSettings()
