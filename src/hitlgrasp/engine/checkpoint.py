"""Checkpoints are safetensors (weights, optimizer state, RNG) plus a JSON file (config, progress); never pickles."""

from __future__ import annotations

import json
from pathlib import Path

import torch
from safetensors.torch import load_file, save_file
from torch import nn

from hitlgrasp.engine.checkpoint_info import CheckpointError, paths, read_info
from hitlgrasp.files import atomic_write, atomic_write_text

__all__ = ["CheckpointError", "average_weights", "export_weights", "load_checkpoint", "load_weights_but", "paths",
           "read_info", "save_checkpoint"]


def _optimizer_tensors(optimizer: torch.optim.Optimizer) -> tuple[dict[str, torch.Tensor], dict]:
    state = optimizer.state_dict()
    tensors, scalars = {}, {}
    for pid, entry in state["state"].items():
        for key, value in entry.items():
            if torch.is_tensor(value):
                tensors[f"optim.{pid}.{key}"] = value.detach().clone().contiguous()
            else:
                scalars[f"{pid}.{key}"] = value
    return tensors, {"param_groups": state["param_groups"], "scalars": scalars}


def model_state(model: nn.Module) -> dict[str, torch.Tensor]:
    """What a checkpoint keeps of a model: its ``checkpoint_state()`` when it has one (a model that reuses a
    pretrained encoder from its own folder leaves the frozen part out), else its whole state dict."""
    state = getattr(model, "checkpoint_state", None)
    return state() if callable(state) else model.state_dict()


def load_weights_but(model: nn.Module, stem: Path, part: str | tuple[str, ...], option: str) -> None:
    """A trained model's weights into ``model``, leaving the module named ``part`` (or each of several) as it
    is (for a later stage that trains that part alone on a frozen model; a checkpoint that has the part too
    gives only the rest). CheckpointError, naming the config ``option``, when the checkpoint is not of these
    settings."""
    prefixes = tuple(f"{name}." for name in ((part,) if isinstance(part, str) else part))
    weights, _ = paths(stem)
    try:
        tensors = load_file(str(weights))
    except Exception as err:  # a missing or corrupt file; safetensors raises its own error types
        raise CheckpointError(f"{option}: cannot read {weights}: {err}") from None
    external = getattr(model, "external_keys", None)
    skipped = external() if callable(external) else set()
    own = {k: v for k, v in model.state_dict().items() if not k.startswith(prefixes) and k not in skipped}
    given = {k[len("model."):]: v for k, v in tensors.items()
             if k.startswith("model.") and not k[len("model."):].startswith(prefixes)}
    if set(given) != set(own) or any(given[k].shape != own[k].shape for k in own):
        raise CheckpointError(f"{option}: {weights} is not a model of these settings")
    model.load_state_dict({**model.state_dict(), **{k: v.to(own[k].dtype) for k, v in given.items()}})


def save_checkpoint(stem: Path, model: nn.Module, info: dict, optimizer: torch.optim.Optimizer | None = None,
                    generator: torch.Generator | None = None, averaged: nn.Module | None = None) -> Path:
    """Write ``stem.safetensors`` and ``stem.json`` atomically (a crash never leaves half a file).
    ``averaged`` (the weight average of a training run) is kept beside the weights, for a resume."""
    weights, meta = paths(stem)
    tensors = {f"model.{k}": v.detach().contiguous() for k, v in model_state(model).items()}
    if averaged is not None:
        tensors.update({f"average.{k}": v.detach().contiguous() for k, v in averaged.state_dict().items()})
    info = dict(info)
    if optimizer is not None:
        optim_tensors, optim_meta = _optimizer_tensors(optimizer)
        tensors.update(optim_tensors)
        info["optimizer"] = optim_meta
    if generator is not None:  # a training checkpoint: keep every random stream, so a resume is exact
        tensors["rng.generator"] = generator.get_state()
        tensors["rng.torch"] = torch.get_rng_state()
    atomic_write(weights, lambda tmp: save_file(tensors, str(tmp)))
    atomic_write_text(meta, json.dumps(info, indent=1))
    return weights


def load_checkpoint(stem: Path, model: nn.Module, optimizer: torch.optim.Optimizer | None = None,
                    generator: torch.Generator | None = None, averaged: nn.Module | None = None,
                    may_lack: frozenset[str] = frozenset()) -> dict:
    """Load weights (and optionally optimizer, RNG state and weight average) in place; returns the JSON info.
    ``may_lack``: weights the file need not hold (they keep the model's own values)."""
    weights, _ = paths(stem)
    info = read_info(stem)
    if not weights.exists():
        raise CheckpointError(f"checkpoint weights not found: {weights}")
    try:
        tensors = load_file(str(weights))
    except Exception as err:  # safetensors raises its own error types for corrupt files
        raise CheckpointError(f"cannot read checkpoint {weights}: {err}") from None
    state = {k[len("model."):]: v for k, v in tensors.items() if k.startswith("model.")}
    external = getattr(model, "external_keys", None)
    external = external() if callable(external) else set()
    try:
        missing, unexpected = model.load_state_dict(state, strict=False)
    except RuntimeError as err:
        raise CheckpointError(f"checkpoint {weights} does not fit this model: {str(err).splitlines()[0]}") from None
    missing = [k for k in missing if k not in external and k not in may_lack]
    if missing or unexpected:
        shown = ", ".join((missing or unexpected)[:3])
        raise CheckpointError(f"checkpoint {weights} does not fit this model: "
                              f"{'missing' if missing else 'unexpected'} keys {shown}")
    if optimizer is not None and "optimizer" in info:
        meta = info["optimizer"]
        restored: dict = {}
        for key, value in tensors.items():
            if key.startswith("optim."):
                _, pid, name = key.split(".", 2)
                restored.setdefault(int(pid), {})[name] = value
        for key, value in meta["scalars"].items():
            pid, name = key.split(".", 1)
            restored.setdefault(int(pid), {})[name] = value
        optimizer.load_state_dict({"state": restored, "param_groups": meta["param_groups"]})
    average = {k[len("average."):]: v for k, v in tensors.items() if k.startswith("average.")}
    if averaged is not None and average:
        averaged.load_state_dict(average)
    if generator is not None and "rng.generator" in tensors:
        generator.set_state(tensors["rng.generator"])
        torch.set_rng_state(tensors["rng.torch"])
    return info


def _model_tensors(stem: Path) -> dict[str, torch.Tensor]:
    weights, _ = paths(stem)
    try:
        tensors = load_file(str(weights))
    except Exception as err:  # safetensors raises its own error types for corrupt files
        raise CheckpointError(f"cannot read checkpoint {weights}: {err}") from None
    return {k: v for k, v in tensors.items() if k.startswith("model.")}


def average_weights(stems: list[Path]) -> dict[str, torch.Tensor]:
    """The uniform average of checkpoints' floating point weights (a "model soup", Wortsman et al. 2022:
    runs trained on from one start can be averaged in weight space, so the average costs no more to run
    than one of them); integer tensors (batch counters) are the first one's. CheckpointError when the
    checkpoints do not hold the same tensors."""
    first = _model_tensors(stems[0])
    sums = {k: v.double() if v.is_floating_point() else v for k, v in first.items()}
    for stem in stems[1:]:
        other = _model_tensors(stem)
        if set(other) != set(first) or any(other[k].shape != v.shape for k, v in first.items()):
            raise CheckpointError(f"{paths(stem)[0]} does not hold the same weights as {paths(stems[0])[0]}")
        for key, value in other.items():
            if value.is_floating_point():
                sums[key] = sums[key] + value.double()
    return {k: (v / len(stems)).to(first[k].dtype) if v.is_floating_point() else v for k, v in sums.items()}


def export_weights(stem: Path, out: Path, half: bool = True, config: dict | None = None,
                   average_with: tuple[Path, ...] = ()) -> Path:
    """A checkpoint's weights and JSON for shipping: no optimizer, RNG or weight-average state, and floating
    point tensors in half precision when ``half`` (loading casts them back to the model's own precision);
    ``config``, when given, replaces the run config it records; ``average_with``, checkpoints whose weights
    are averaged with this one's (:func:`average_weights`; the JSON is this checkpoint's, naming them)."""
    tensors = average_weights([stem, *average_with]) if average_with else _model_tensors(stem)
    kept = {k: (v.half() if half and v.is_floating_point() else v).contiguous() for k, v in tensors.items()}
    info = {k: v for k, v in read_info(stem).items() if k != "optimizer"}
    if average_with:
        info["averaged_with"] = [str(s) for s in average_with]
    if config is not None:
        info["config"] = config
    out_weights, out_meta = paths(out)
    atomic_write(out_weights, lambda tmp: save_file(kept, str(tmp)))
    atomic_write_text(out_meta, json.dumps(info | {"half_precision": half}, indent=1))
    return out_weights
