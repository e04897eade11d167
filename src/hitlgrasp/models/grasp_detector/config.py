"""Configuration of the grasp detector: architecture (``model``), training and evaluation sections."""

from __future__ import annotations

from typing import Annotated, ClassVar, Literal

from pydantic import Field, model_validator

from hitlgrasp.config import RunConfig, Section
from hitlgrasp.engine.settings import TrainSettings

Count = Annotated[int, Field(ge=1)]
Size = Annotated[int, Field(ge=32, le=4096)]
Share = Annotated[float, Field(gt=0, le=1)]


class GraspDetectorConfig(Section):
    """The network itself; ``use_k`` selects K-GPN (conditioned on a grounded box) or End2End MultiGrasp."""

    backbone: Literal["compact", "resnet50", "resnet101"] = "compact"
    backbone_weights: str | None = None  # a local file; nothing is fetched
    width: Size = 320
    height: Size = 240
    channels: Annotated[tuple[Count, ...], Field(min_length=2)] = (24, 48, 96)
    use_k: bool = True
    surface_head: bool = True
    # grasp boxes at 320x240: sqrt(w*h) 12..29 px, h/w 0.2..0.9 (5th to 95th percentile of generated scenes)
    anchor_sizes: Annotated[tuple[Count, ...], Field(min_length=1)] = (11, 15, 20, 27, 36)
    anchor_ratios: Annotated[tuple[Annotated[float, Field(gt=0)], ...], Field(min_length=1)] = (0.25, 0.45, 0.8)
    roi_context: Annotated[float, Field(ge=1)] = 1.2  # pool a square of this many times the box's longer side
    roi_sampling: Count = 2  # RoIAlign points per bin and axis; its CPU backward costs in proportion to their square
    rpn_batch_per_image: Count = 256
    rpn_pre_nms_train: Count = 1000
    rpn_post_nms_train: Count = 300
    rpn_pre_nms_test: Count = 400
    rpn_post_nms_test: Count = 100
    rpn_nms: Share = 0.7
    object_context: Annotated[int, Field(ge=0)] = 0  # K-GPN only: width of the pooled embedding of box k (0: none)
    context_layers: Count = 1  # fully connected layers that mix a region with k's embedding and its place in k
    object_class_loss: Annotated[float, Field(ge=0)] = 0.0  # weight of an auxiliary loss naming k's class
    # K-GPN with an object context only: k's class is an input too (added to k's embedding, zero at the start, so
    # a file trained without it is where training on starts); an image whose class is not given reads "unknown"
    class_input: bool = False
    roi_positives: Count = 128
    roi_negatives: Count = 128
    roi_hard_negatives: Annotated[int, Field(ge=0)] = 0  # of the negatives, the best-scoring ones (hard mining)
    roi_size: Count = 7
    head_dim: Count = 256
    detections_per_image: Count = 20
    # the test-time flip scores only this many of each image's best proposals again in the mirror image; the
    # rest keep the image's own outputs (0: all of them, twice the second stage's work)
    flip_proposals: Annotated[int, Field(ge=0)] = 0
    output_nms: Share = 0.3
    tiou_threshold: Share = 0.5
    iou_threshold: Share = 0.5

    @model_validator(mode="after")
    def _class_input_needs_the_object_context(self) -> GraspDetectorConfig:
        if self.class_input and not (self.use_k and self.object_context):
            raise ValueError("class_input needs use_k and an object_context: the class is added to k's embedding")
        return self


class GraspTrainSettings(TrainSettings):
    """The engine's settings plus what only grasp training uses."""

    colour_jitter: Annotated[float, Field(ge=0, le=1)] = 0.0  # random brightness, contrast, saturation
    # the k drawn in training: a collision-free object with grasps ("free"), or any object with grasps ("any")
    train_k: Literal["free", "any"] = "free"
    validation_images: Count | None = 100  # val images scored at each validation to keep "best" (None: all)
    # share of training images whose k is the region detector's box of the chosen object (the region that
    # overlaps it most, if by IoU >= 0.5), as the pipelines hand K-GPN, instead of its labelled box
    k_from_regions: Annotated[float, Field(ge=0, le=1)] = 0.0
    k_detector: str = "weights/region_detector"  # the region detector those boxes come from
    # more generated roots to learn from, every image of each (and its mirror): scenes of another seed, never
    # the val or test images of the root trained on
    extra_roots: tuple[str, ...] = ()
    # with model.class_input: share of training images whose k's class is withheld ("unknown"), so that the
    # model still grasps well where nobody names the object, and leans less on a class the detector got wrong
    class_dropout: Annotated[float, Field(ge=0, le=1)] = 0.2


class GraspEvalSettings(Section):
    """How predictions are made when scoring (in validation too); none of it changes the weights."""

    flip_test: bool = False  # average each region over the image and its mirror image (twice the head's work)
    batch_size: Count = 8


# keys that lived in the model section before the run config had train and eval sections
_LEGACY_TRAIN_KEYS = ("colour_jitter", "validation_images", "train_k")
_LEGACY_EVAL_KEYS = ("flip_test",)


class GraspRunConfig(RunConfig):
    model: GraspDetectorConfig = GraspDetectorConfig()
    train: GraspTrainSettings = GraspTrainSettings()
    eval: GraspEvalSettings = GraspEvalSettings()
    moved_keys: ClassVar[dict[str, str]] = ({f"model.{k}": f"train.{k}" for k in _LEGACY_TRAIN_KEYS}
                                            | {f"model.{k}": f"eval.{k}" for k in _LEGACY_EVAL_KEYS})


def upgrade_legacy_info(info: dict) -> dict:
    """The run config of a checkpoint written before the sections existed ("model_config" and "train")."""
    model = dict(info.get("model_config") or {})
    train = dict(info.get("train") or {})
    evaluation: dict = {}
    for key in _LEGACY_TRAIN_KEYS:
        if key in model:
            train[key] = model.pop(key)
    for key in _LEGACY_EVAL_KEYS:
        if key in model:
            evaluation[key] = model.pop(key)
    model.pop("extra", None)  # free-form notes, with no effect on the model
    return {"model": model, "train": train, "eval": evaluation}
