"""The grasp detector's entry in the task registry: ``hitlgrasp train grasp`` / ``hitlgrasp eval grasp``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hitlgrasp.config import ConfigError
from hitlgrasp.models.grasp_detector.config import GraspRunConfig, upgrade_legacy_info
from hitlgrasp.paths import DEFAULT_GRASP_WEIGHTS
from hitlgrasp.registry import EvalReport, EvalRequest, TaskSpec, register


def build_model(config: GraspRunConfig) -> Any:
    from hitlgrasp.models.grasp_detector.model import GraspDetector

    return GraspDetector(config.model)


def training(config: GraspRunConfig, data: Path) -> tuple[Any, Any]:
    """The task (validating on val) and the train split with mirrored copies, with every image of
    ``train.extra_roots``."""
    from torch.utils.data import ConcatDataset

    from hitlgrasp.data.grasp_dataset import GraspDataset
    from hitlgrasp.data.records import checked_extra_roots, checked_train_and_val
    from hitlgrasp.models.grasp_detector.training import GraspTask, training_region_boxes

    m = config.model
    if config.train.extra_roots and config.train.k_from_regions:
        raise ConfigError("train.k_from_regions reads the regions of the root trained on only; "
                          "leave train.extra_roots empty with it")
    train_set, val_set = checked_train_and_val(GraspDataset, data, m.width, m.height)
    extra = checked_extra_roots(GraspDataset, config.train.extra_roots, data, m.width, m.height)
    regions = training_region_boxes(data, config) if m.use_k and config.train.k_from_regions else None
    return GraspTask(config, val_set, regions), ConcatDataset([train_set, *extra]) if extra else train_set


def eval_options() -> list[Any]:
    import click

    return [
        click.Option(["--mode"], required=True, type=click.Choice(["oracle", "end2end"]),
                     help="oracle: K-GPN given the target's labelled box as k; end2end: no k."),
        click.Option(["--any-free"], is_flag=True,
                     help="end2end only: also count a grasp on any collision-free object, not just the target."),
        click.Option(["--flip-test/--no-flip-test"], default=None,
                     help="Average each region over the image and its mirror image, or not; default: as the "
                          "checkpoint's eval section says (sugar for --set eval.flip_test=...)."),
        click.Option(["--unnamed"], is_flag=True,
                     help="oracle, a model with the class input: withhold k's class (\"unknown\"), as where "
                          "nobody names the object."),
    ]


def default_checkpoint(options: dict[str, Any]) -> Path:
    return DEFAULT_GRASP_WEIGHTS[options["mode"]]


def evaluate(model: Any, config: GraspRunConfig, request: EvalRequest) -> EvalReport:
    """R@1..10 and P@1..10 (percent), scored on each image's target object (or any free one)."""
    from hitlgrasp.data.grasp_dataset import GraspDataset
    from hitlgrasp.evaluation.grasp_eval import evaluate_grasps
    from hitlgrasp.evaluation.metrics import CUTOFFS

    mode, any_free, flip = request.options["mode"], request.options["any_free"], request.options["flip_test"]
    if mode == "oracle" and not config.model.use_k:
        raise ValueError("this is an End2End model (no k); use --mode end2end or a K-GPN checkpoint")
    if any_free and mode != "end2end":
        raise ValueError("--any-free applies to --mode end2end only: oracle must hit the object it is given")
    flip_test = config.eval.flip_test if flip is None else flip
    dataset = GraspDataset(request.data, request.split, config.model.width, config.model.height)
    count = min(request.limit or len(dataset), len(dataset))
    metrics = evaluate_grasps(model, (dataset[i] for i in range(count)), mode, batch_size=config.eval.batch_size,
                              progress=request.progress, total=count, any_free=any_free, flip_test=flip_test,
                              name_k=not request.options["unnamed"])
    keys = [f"R@{n}" for n in CUTOFFS] + [f"P@{n}" for n in CUTOFFS]
    scored = "any collision-free object" if any_free else "the target object"
    flipped = ", test-time flip" if flip_test else ""
    if config.model.class_input and mode == "oracle":
        flipped += ", k's class withheld" if request.options["unnamed"] else ", told k's class"
    lines = [f"{mode} on {request.data} {request.split}, scored on {scored}{flipped}: {int(metrics['images'])} "
             f"images ({int(metrics['skipped'])} without a collision-free object with grasps)",
             "  ".join(f"{k} {metrics[k]:.1f}" for k in keys)]
    return EvalReport(lines, {k: round(metrics[k], 2) for k in keys} |
                      {"images": int(metrics["images"]), "mode": mode, "any_free": any_free, "flip_test": flip_test,
                       "unnamed": request.options["unnamed"]})


SPEC = register(TaskSpec(
    name="grasp",
    summary="K-GPN grasp detector conditioned on a grounded box k, or End2End MultiGrasp (model.use_k false).",
    config_class=GraspRunConfig,
    build_model=build_model,
    training=training,
    evaluate=evaluate,
    default_checkpoint=default_checkpoint,
    eval_options=eval_options,
    upgrade_legacy=upgrade_legacy_info,
))
