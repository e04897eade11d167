"""The captioner's entry in the task registry: ``hitlgrasp train captioner`` / ``eval captioner``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hitlgrasp.config import ConfigError
from hitlgrasp.models.captioner.config import CaptionerRunConfig
from hitlgrasp.paths import DEFAULT_CAPTIONER_WEIGHTS
from hitlgrasp.registry import EvalReport, EvalRequest, TaskSpec, register


def build_model(config: CaptionerRunConfig) -> Any:
    from hitlgrasp.models.captioner.model import Captioner

    return Captioner(config.model)


def _starting_config(config: CaptionerRunConfig) -> CaptionerRunConfig:
    """With ``train.init_from``, the model section of that run (its vocabulary, detector and sizes)."""
    from hitlgrasp.engine.checkpoint_info import CheckpointError
    from hitlgrasp.registry import checkpoint_config

    if not config.train.init_from:
        return config
    try:
        spec, start, _ = checkpoint_config(Path(config.train.init_from))
    except CheckpointError as err:
        raise ConfigError(f"train.init_from: {err}") from None
    if spec.name != "captioner":
        raise ConfigError(f"train.init_from: {config.train.init_from} is a {spec.name} checkpoint, not a captioner")
    return config.model_copy(update={"model": start.model})


def training(config: CaptionerRunConfig, data: Path) -> tuple[Any, Any]:
    """The task (validating on val) and the train split's images that have a grasp description, their
    regions detected once by the configured region detector (cached)."""
    from hitlgrasp.models.captioner.model import caption_vocabulary
    from hitlgrasp.models.captioner.samples import caption_samples
    from hitlgrasp.models.captioner.training import CaptionerTask
    from hitlgrasp.models.region_detector.cache import detector_for_training
    from hitlgrasp.models.region_detector.inputs import input_size

    config = _starting_config(config)
    m = config.model
    detector, sha = detector_for_training(data, m.detector, m.detector_sha256)
    train_set = [s for mirrored in ((False, True) if config.train.flip else (False,))
                 for s in caption_samples(data, "train", detector, sha, m.class_features, mirrored=mirrored)
                 if s.targets]
    val_set = caption_samples(data, "val", detector, sha, m.class_features, config.train.validation_images)
    vocabulary = m.vocabulary or caption_vocabulary([t for s in train_set for t in s.targets])
    model = m.model_copy(update={"vocabulary": tuple(vocabulary), "detector_sha256": sha,
                                 "input_dim": input_size(detector.config.feature_dim, m.class_features)})
    config = config.model_copy(update={"model": model})
    return CaptionerTask(config, train_set, val_set), train_set


def evaluate(model: Any, config: CaptionerRunConfig, request: EvalRequest) -> EvalReport:
    """Accuracy (true, subject collision-free), subject accuracy and CIDEr-D of the beam-search explanation
    of every image; ``--predictions`` writes them as JSON lines."""
    import json

    from hitlgrasp.commands.common import ensure_writable_file
    from hitlgrasp.evaluation.caption_eval import caption_metrics
    from hitlgrasp.models.captioner.samples import caption_samples
    from hitlgrasp.models.captioner.training import explain_samples
    from hitlgrasp.models.region_detector.cache import load_matching_detector

    predictions = request.options.get("predictions")
    ensure_writable_file(predictions)
    if request.options.get("top_beam"):
        model.config = model.config.model_copy(update={"region_check": False, "detected_classes_only": False})
    m = config.model
    detector, sha = load_matching_detector(m.detector, m.detector_sha256)
    samples = caption_samples(request.data, request.split, detector, sha, m.class_features, request.limit,
                              request.progress, keep_vectors=model.config.relation_check is not None)
    if not samples:
        raise ValueError(f"the {request.split} split is empty")
    captions = list(explain_samples(model, samples, config.eval.batch_size))
    metrics = caption_metrics((s.record, c.text, s.targets) for s, c in zip(samples, captions))
    if predictions is not None:
        predictions.write_text("".join(json.dumps({"image_id": s.image_id, "text": c.text, "score": round(c.score, 4)})
                                       + "\n" for s, c in zip(samples, captions)))
    lines = [f"captioner on {request.data} {request.split}: {len(samples)} images",
             f"accuracy {metrics['accuracy']:.1f}  subject_accuracy {metrics['subject_accuracy']:.1f}  "
             f"CIDEr-D {metrics['CIDEr-D']:.1f}"]
    return EvalReport(lines, {k: round(v, 2) for k, v in metrics.items() if k != "n"} | {"images": len(samples)})


def eval_options() -> list[Any]:
    import click

    return [click.Option(["--predictions"], type=click.Path(dir_okay=False, path_type=Path),
                         help='Write each image\'s explanation as JSON lines {"image_id", "text", "score"}.'),
            click.Option(["--top-beam"], is_flag=True,
                         help="Say the most probable beam of the unconstrained search, without checking it "
                              "against the detected regions.")]


SPEC = register(TaskSpec(
    name="captioner",
    summary="Self-explanation: meshed-memory transformer (M²) over detected regions, XE then subject-aware SCST.",
    config_class=CaptionerRunConfig,
    build_model=build_model,
    training=training,
    evaluate=evaluate,
    default_checkpoint=lambda options: DEFAULT_CAPTIONER_WEIGHTS,
    eval_options=eval_options,
))
