"""The region detector's entry in the task registry: ``hitlgrasp train detector`` / ``eval detector``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hitlgrasp.config import ConfigError
from hitlgrasp.models.region_detector.config import RegionDetectorRunConfig
from hitlgrasp.paths import DEFAULT_DETECTOR_WEIGHTS
from hitlgrasp.registry import EvalReport, EvalRequest, TaskSpec, register


def build_model(config: RegionDetectorRunConfig) -> Any:
    from hitlgrasp.models.region_detector.model import RegionDetector

    return RegionDetector(config.model)


def _stage_config(config: RegionDetectorRunConfig) -> RegionDetectorRunConfig:
    """For a ``train.stage`` on a trained detector: the detector settings of ``train.detector_from``, so that
    the frozen detector is built exactly as it was trained, with this config's crop classifier
    ("crop_classifier"), with a vector head ("box_head"; its crop classifier kept) or with a vector head and
    encoder ("encoder")."""
    from hitlgrasp.engine.checkpoint_info import CheckpointError
    from hitlgrasp.registry import checkpoint_config

    t = config.train
    if not t.detector_from:
        raise ConfigError(f"train.stage \"{t.stage}\" needs train.detector_from (a detector checkpoint)")
    if t.stage == "crop_classifier" and config.model.crop_classifier is None:
        raise ConfigError("train.stage \"crop_classifier\" needs model.crop_classifier")
    try:
        spec, start, _ = checkpoint_config(Path(t.detector_from))
    except CheckpointError as err:
        raise ConfigError(f"train.detector_from: {err}") from None
    if spec.name != "detector":
        raise ConfigError(f"train.detector_from: {t.detector_from} is a {spec.name} checkpoint, not a detector")
    change = {"crop_classifier": {"crop_classifier": config.model.crop_classifier},
              "box_head": {"vector_head": True},
              "encoder": {"vector_head": True, "vector_backbone": True}}[t.stage]
    return config.model_copy(update={"model": start.model.model_copy(update=change)})


def training(config: RegionDetectorRunConfig, data: Path) -> tuple[Any, Any]:
    """The task (validating on val) and the train split with mirrored copies, with every image of
    ``train.extra_roots``."""
    from torch.utils.data import ConcatDataset

    from hitlgrasp.data.detection_dataset import DetectionDataset
    from hitlgrasp.data.records import checked_extra_roots, checked_train_and_val
    from hitlgrasp.models.region_detector.training import RegionDetectorTask

    if config.train.stage != "detector":
        config = _stage_config(config)
    m = config.model
    if config.train.class_map_weight and not m.dense_class_head and config.train.stage in ("detector", "encoder"):
        raise ConfigError("train.class_map_weight needs model.dense_class_head true")
    class_maps = bool(config.train.class_map_weight)
    train_set, val_set = checked_train_and_val(DetectionDataset, data, m.width, m.height, class_maps=class_maps)
    extra = checked_extra_roots(DetectionDataset, config.train.extra_roots, data, m.width, m.height,
                                class_maps=class_maps)
    return RegionDetectorTask(config, val_set), ConcatDataset([train_set, *extra]) if extra else train_set


def evaluate(model: Any, config: RegionDetectorRunConfig, request: EvalRequest) -> EvalReport:
    """mAP@0.5 (percent) over the classes present in the split, and each class's AP."""
    from hitlgrasp.data.detection_dataset import DetectionDataset
    from hitlgrasp.evaluation.detection_eval import mean_average_precision
    from hitlgrasp.models.region_detector.training import detections
    from hitlgrasp.structures.scene import CLASSES

    data = DetectionDataset(request.data, request.split, config.model.width, config.model.height)
    count = min(request.limit or len(data), len(data))
    if count == 0:
        raise ValueError(f"the {request.split} split is empty")
    result = mean_average_precision(detections(model, data, count), config.eval.iou)
    per_class = {CLASSES[int(k.split("/")[1])]: round(v, 2) for k, v in result.items() if k.startswith("AP/")}
    worst = sorted(per_class.items(), key=lambda item: item[1])[:5]
    lines = [f"region detector on {request.data} {request.split}: {count} images",
             f"mAP@{config.eval.iou:g} {result['mAP']:.1f}; lowest AP: "
             + ", ".join(f"{name} {ap:.1f}" for name, ap in worst)]
    return EvalReport(lines, {"mAP@0.5" if config.eval.iou == 0.5 else f"mAP@{config.eval.iou:g}":
                              round(result["mAP"], 2), "images": count, "AP": per_class})


SPEC = register(TaskSpec(
    name="detector",
    summary="Region detector (Faster R-CNN, compact Darknet + FPN): boxes, classes, scores, region features.",
    config_class=RegionDetectorRunConfig,
    build_model=build_model,
    training=training,
    evaluate=evaluate,
    default_checkpoint=lambda options: DEFAULT_DETECTOR_WEIGHTS,
))
