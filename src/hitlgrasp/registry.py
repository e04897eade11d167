"""The task registry: one way in for every model family.

A family registers a :class:`TaskSpec` once (name, config class, how to build the model,
its training task, its evaluation); ``hitlgrasp train TASK`` / ``hitlgrasp eval TASK`` are built
from the registry, and :func:`load_model` builds the right model from the task name that a
checkpoint records. Registration modules import no torch, so listing tasks stays fast.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hitlgrasp.config import ConfigError, RunConfig, validate_config
from hitlgrasp.engine.checkpoint_info import CheckpointError, paths, read_info

# every model family's registration module, imported on first use of the registry
FAMILIES = ("hitlgrasp.models.grasp_detector.registration", "hitlgrasp.models.grounding.registration",
            "hitlgrasp.models.region_detector.registration", "hitlgrasp.models.captioner.registration",
            "hitlgrasp.models.scene_graph.registration", "hitlgrasp.models.occlusion.registration")


@dataclass(frozen=True)
class EvalRequest:
    """What ``hitlgrasp eval TASK`` asks: a data root and split, and the task's own options."""

    data: Path
    split: str
    limit: int | None = None
    options: dict[str, Any] = field(default_factory=dict)
    progress: bool = True


@dataclass
class EvalReport:
    lines: list[str]  # what the command prints
    metrics: dict[str, Any]  # what --json writes


@dataclass(frozen=True)
class TaskSpec:
    name: str
    summary: str  # one line, shown by --help
    config_class: type[RunConfig]
    build_model: Callable[[Any], Any]  # run config -> untrained nn.Module
    training: Callable[[Any, Path], tuple[Any, Any]]  # (run config, data root) -> (TrainingTask, train set)
    evaluate: Callable[[Any, Any, EvalRequest], EvalReport]  # (model, run config, request) -> report
    default_checkpoint: Callable[[dict[str, Any]], Path | None] = lambda options: None
    eval_options: Callable[[], list[Any]] = list  # extra click options of ``hitlgrasp eval TASK``
    upgrade_legacy: Callable[[dict], dict] | None = None  # checkpoint info of before "config" -> run config


_TASKS: dict[str, TaskSpec] = {}
_loaded = False


def register(spec: TaskSpec) -> TaskSpec:
    if spec.name in _TASKS and _TASKS[spec.name] is not spec:
        raise ValueError(f"task {spec.name!r} is registered twice")
    _TASKS[spec.name] = spec
    return spec


def tasks() -> dict[str, TaskSpec]:
    """Every registered task by name."""
    global _loaded
    if not _loaded:
        for module in FAMILIES:
            importlib.import_module(module)
        _loaded = True
    return dict(sorted(_TASKS.items()))


def get_task(name: str) -> TaskSpec:
    known = tasks()
    if name not in known:
        raise KeyError(f"unknown task {name!r}; registered tasks: {', '.join(known)}")
    return known[name]


def checkpoint_stem(checkpoint: Path) -> Path:
    """A stem, a .safetensors/.json file, or a training folder (its ``best``)."""
    checkpoint = Path(checkpoint)
    return checkpoint / "best" if checkpoint.is_dir() else checkpoint


@dataclass
class LoadedModel:
    spec: TaskSpec
    model: Any  # nn.Module in eval mode
    config: RunConfig
    stem: Path


def checkpoint_config(checkpoint: Path) -> tuple[TaskSpec, RunConfig, Path]:
    """(task, run config, stem) that a checkpoint records; CheckpointError when any of it is unusable."""
    stem = checkpoint_stem(checkpoint)
    info = read_info(stem)
    name = info.get("task")
    if not isinstance(name, str):
        raise CheckpointError(f"{paths(stem)[1]}: names no task")
    try:
        spec = get_task(name)
    except KeyError as err:
        raise CheckpointError(f"{paths(stem)[1]}: {err.args[0]}") from None
    if "config" in info:
        data = info["config"]
    elif spec.upgrade_legacy is not None and isinstance(info.get("model_config"), dict):
        data = spec.upgrade_legacy(info)
    else:
        raise CheckpointError(f"{paths(stem)[1]}: records no run config")
    try:
        return spec, validate_config(spec.config_class, data, str(paths(stem)[1])), stem
    except ConfigError as err:
        raise CheckpointError(str(err)) from None


def load(checkpoint: Path) -> LoadedModel:
    """The model a checkpoint holds, built for the task it names, with its weights, in eval mode."""
    from hitlgrasp.engine.checkpoint import load_checkpoint

    spec, config, stem = checkpoint_config(checkpoint)
    model = spec.build_model(config)
    load_checkpoint(stem, model)
    return LoadedModel(spec, model.eval(), config, stem)


def load_model(checkpoint: Path) -> Any:
    """Just the model of :func:`load`."""
    return load(checkpoint).model
