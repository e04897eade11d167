"""The occlusion reader's entry in the task registry: ``hitlgrasp train occlusion`` / ``eval occlusion``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hitlgrasp.models.occlusion.config import OcclusionRunConfig
from hitlgrasp.registry import EvalReport, EvalRequest, TaskSpec, register


def build_model(config: OcclusionRunConfig) -> Any:
    from hitlgrasp.models.occlusion.model import OcclusionNet

    return OcclusionNet(config.model)


def training(config: OcclusionRunConfig, data: Path) -> tuple[Any, Any]:
    """The task (validating on val's detected regions, detected once and cached) and the true boxes of the train
    split and of every image of ``train.extra_roots``."""
    from hitlgrasp.data.class_maps import check_class_maps
    from hitlgrasp.data.records import SceneRecords, extra_root_paths
    from hitlgrasp.models.occlusion.samples import pair_samples, truth_sample
    from hitlgrasp.models.occlusion.training import OcclusionTask
    from hitlgrasp.models.region_detector.cache import detector_for_training

    m = config.model
    extra = extra_root_paths(config.train.extra_roots, data)
    for root in extra:  # every file read now, so that a broken one stops training before its first step
        SceneRecords(root, None).check()
    detector, sha = detector_for_training(data, m.detector, m.detector_sha256)
    model = m.model_copy(update={"detector_sha256": sha})
    c = detector.config
    records = [r for root, split in [(data, "train"), *((root, None) for root in extra)]
               for r in SceneRecords(root, split)]
    check_class_maps(records, c.width, c.height, m.depth, "the occlusion reader")
    train_set = [truth_sample(r, c.width, c.height, model) for r in records]
    val_set = pair_samples(data, "val", detector, sha, model, config.train.validation_images)
    return OcclusionTask(config.model_copy(update={"model": model}), val_set), train_set


def evaluate(model: Any, config: OcclusionRunConfig, request: EvalRequest) -> EvalReport:
    """How well the reader ranks covered objects' regions first, and how many touching pairs it reads right."""
    from hitlgrasp.models.occlusion.samples import pair_samples
    from hitlgrasp.models.occlusion.training import occlusion_metrics
    from hitlgrasp.models.region_detector.cache import load_matching_detector

    m = config.model
    detector, sha = load_matching_detector(m.detector, m.detector_sha256)
    samples = pair_samples(request.data, request.split, detector, sha, m, request.limit, request.progress)
    if not samples:
        raise ValueError(f"the {request.split} split is empty")
    metrics = occlusion_metrics(model, samples)
    lines = [f"occlusion reader on {request.data} {request.split}: {len(samples)} images",
             f"covered_auc {metrics['covered_auc']:.1f}  pair_accuracy {metrics['pair_accuracy']:.1f}  "
             f"on_recall {metrics['on_recall']:.1f}"]
    return EvalReport(lines, {k: round(v, 2) for k, v in metrics.items()} | {"images": len(samples)})


SPEC = register(TaskSpec(
    name="occlusion",
    summary="Which of two touching regions lies on the other, from their pixels (and depth); a pilot, no weights.",
    config_class=OcclusionRunConfig,
    build_model=build_model,
    training=training,
    evaluate=evaluate,
))
