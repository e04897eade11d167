"""Configuration of the region detector (torchvision Faster R-CNN, compact Darknet + FPN, from scratch)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from hitlgrasp.config import RunConfig, Section
from hitlgrasp.engine.settings import TrainSettings

Count = Annotated[int, Field(ge=1)]
Size = Annotated[int, Field(ge=32, le=4096)]
Unit = Annotated[float, Field(ge=0, le=1)]


class CropClassifierConfig(Section):
    """The second stage that names each detected region from its own crop (crop_classifier.py)."""

    size: Annotated[int, Field(ge=16, le=256)] = 48  # crops are size x size pixels
    channels: Annotated[tuple[Count, ...], Field(min_length=2, max_length=6)] = (24, 48, 96, 192)
    hidden: Count = 256
    margin: Annotated[float, Field(ge=1.0, le=3.0)] = 1.15  # the crop's side over the box's longer side
    dropout: Annotated[float, Field(ge=0, lt=1)] = 0.2
    jitter: Annotated[float, Field(ge=0, le=1)] = 0.08  # training: box centre and size noise, fractions of it
    loose_jitter: Annotated[float, Field(ge=0, le=1)] = 0.3  # training: a second, looser box per object
    # how much the crop classifier's log-probabilities count against the box head's (1: only the crops)
    crop_weight: Annotated[float, Field(ge=0, le=1)] = 1.0
    labels_per_region: Count = 1  # a region becomes a detection of each of its this many likeliest classes
    # inference: only each image's this many best detections are cropped and named again; the others keep the
    # box head's class and score (0: all of them). The crops are most of the detector's time.
    max_crops: Annotated[int, Field(ge=0)] = 0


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
    # box voting at inference (box_voting.py): each box kept by the per-class NMS as the score-weighted mean of
    # the boxes of its class it suppressed (IoU >= nms_threshold) and itself; "crops": only the crop classifier
    # reads the voted boxes, the detections keep the box head's; "detections": the detections are voted too
    box_voting: Literal["none", "crops", "detections"] = "none"
    # a training-only 1x1 head naming every pyramid cell's class (train.class_map_weight)
    dense_class_head: bool = False
    # a second stage naming each detected region from its own crop (trained by train.stage "crop_classifier")
    crop_classifier: CropClassifierConfig | None = None
    # a copy of the box head as the detector trained it, which gives each region's vector (what the captioner,
    # scene graph and grounding learnt to read), so that the box head proper can be trained on (train.stage
    # "box_head") to place and name the detections better without changing what a region's vector means
    vector_head: bool = False
    # with it, a frozen copy of the encoder as the detector trained it, which the vector head reads and whose
    # pyramid the grounding model shares, so that the encoder itself can be trained on (train.stage "encoder")
    vector_backbone: bool = False


class RegionDetectorTrainSettings(TrainSettings):
    validation_images: Count | None = 150
    # weight of the dense class loss from a generated root's segmentation maps (needs
    # model.dense_class_head; 0: none)
    class_map_weight: Annotated[float, Field(ge=0)] = 0.0
    # "detector": the Faster R-CNN; "crop_classifier": only the crop classifier, on top of the frozen detector
    # of train.detector_from (a detector checkpoint, whose model settings this run keeps); "box_head": only the
    # box head and its class and box layers, on that detector's frozen encoder and RPN (model.vector_head on);
    # "encoder": the whole Faster R-CNN trained on from that detector, its region vectors and crop classifier
    # kept as they are (model.vector_head and model.vector_backbone on)
    stage: Literal["detector", "crop_classifier", "box_head", "encoder"] = "detector"
    detector_from: str | None = None
    # more generated roots to learn from, every image of each (and its mirror): scenes of another seed, never
    # the val or test images of the root trained on
    extra_roots: tuple[str, ...] = ()


class RegionDetectorEvalSettings(Section):
    iou: Annotated[float, Field(gt=0, le=1)] = 0.5


class RegionDetectorRunConfig(RunConfig):
    model: RegionDetectorConfig = RegionDetectorConfig()
    train: RegionDetectorTrainSettings = RegionDetectorTrainSettings()
    eval: RegionDetectorEvalSettings = RegionDetectorEvalSettings()
