"""The scene-graph baseline's entry in the task registry: ``hitlgrasp train scenegraph`` / ``eval scenegraph``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hitlgrasp.models.scene_graph.config import SceneGraphRunConfig
from hitlgrasp.paths import DEFAULT_SCENE_GRAPH_WEIGHTS
from hitlgrasp.registry import EvalReport, EvalRequest, TaskSpec, register


def build_model(config: SceneGraphRunConfig) -> Any:
    from hitlgrasp.models.scene_graph.model import SceneGraphModel

    return SceneGraphModel(config.model)


def training(config: SceneGraphRunConfig, data: Path) -> tuple[Any, Any]:
    """The task (validating on val) and the train split with every image of ``train.extra_roots``, their regions
    detected once (cached)."""
    from hitlgrasp.data.records import SceneRecords, extra_root_paths
    from hitlgrasp.models.region_detector.cache import detector_for_training
    from hitlgrasp.models.region_detector.inputs import input_size
    from hitlgrasp.models.scene_graph.samples import graph_samples
    from hitlgrasp.models.scene_graph.training import SceneGraphTask

    m = config.model
    extra = extra_root_paths(config.train.extra_roots, data)
    for root in extra:  # every file read now, so that a broken one stops training before its first step
        SceneRecords(root, None).check()
    detector, sha = detector_for_training(data, m.detector, m.detector_sha256)
    model = m.model_copy(update={"detector_sha256": sha,
                                 "input_dim": input_size(detector.config.feature_dim, class_features=True)})
    train_set = graph_samples(data, "train", detector, sha, model)
    for root in extra:
        train_set += graph_samples(root, None, detector, sha, model)
    val_set = graph_samples(data, "val", detector, sha, model, config.train.validation_images)
    return SceneGraphTask(config.model_copy(update={"model": model}), val_set), train_set


def evaluate(model: Any, config: SceneGraphRunConfig, request: EvalRequest) -> EvalReport:
    """Predicate recall@K of the generated graph and how often the chosen node is collision-free."""
    from hitlgrasp.evaluation.scene_graph_eval import scene_graph_metrics
    from hitlgrasp.models.region_detector.cache import load_matching_detector
    from hitlgrasp.models.scene_graph.samples import graph_samples
    from hitlgrasp.models.scene_graph.training import predict_graph

    m, e = config.model, config.eval
    detector, sha = load_matching_detector(m.detector, m.detector_sha256)
    samples = graph_samples(request.data, request.split, detector, sha, m, request.limit, request.progress)
    if not samples:
        raise ValueError(f"the {request.split} split is empty")
    metrics = scene_graph_metrics([predict_graph(model, s) for s in samples], e.top_k, e.iou)
    recall = f"predicate_recall@{e.top_k}"
    lines = [f"scene graph on {request.data} {request.split}: {len(samples)} images",
             f"node_accuracy {metrics['node_accuracy']:.1f}  {recall} {metrics[recall]:.1f}"]
    return EvalReport(lines, {k: round(v, 2) for k, v in metrics.items() if k != "images"}
                      | {"images": len(samples)})


SPEC = register(TaskSpec(
    name="scenegraph",
    summary="SceneGraph-Rep baseline: iterative message passing over detected regions, RGCN graspability.",
    config_class=SceneGraphRunConfig,
    build_model=build_model,
    training=training,
    evaluate=evaluate,
    default_checkpoint=lambda options: DEFAULT_SCENE_GRAPH_WEIGHTS,
))
