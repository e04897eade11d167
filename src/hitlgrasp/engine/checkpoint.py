"""Checkpoints are safetensors (weights, optimizer state, RNG) plus a JSON file (config, progress); never pickles."""

from __future__ import annotations

import json
import os
from pathlib import Path

import torch
from safetensors.torch import load_file, save_file
from torch import nn


class CheckpointError(Exception):
    """A checkpoint that is missing, incomplete or of another model."""


def paths(stem: Path) -> tuple[Path, Path]:
    stem = Path(stem)
    if stem.suffix in (".safetensors", ".json"):
        stem = stem.with_suffix("")
    return stem.with_suffix(".safetensors"), stem.with_suffix(".json")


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


def save_checkpoint(stem: Path, model: nn.Module, info: dict, optimizer: torch.optim.Optimizer | None = None,
                    generator: torch.Generator | None = None, averaged: nn.Module | None = None) -> Path:
    """Write ``stem.safetensors`` and ``stem.json`` atomically (a crash never leaves half a file).
    ``averaged`` (the weight average of a training run) is kept beside the weights, for a resume."""
    weights, meta = paths(stem)
    weights.parent.mkdir(parents=True, exist_ok=True)
    tensors = {f"model.{k}": v.detach().contiguous() for k, v in model.state_dict().items()}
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
    tmp_w, tmp_m = weights.with_name(weights.name + ".part"), meta.with_name(meta.name + ".part")
    save_file(tensors, str(tmp_w))
    tmp_m.write_text(json.dumps(info, indent=1))
    os.replace(tmp_w, weights)
    os.replace(tmp_m, meta)
    return weights


def read_info(stem: Path) -> dict:
    _, meta = paths(stem)
    if not meta.exists():
        raise CheckpointError(f"checkpoint config not found: {meta}")
    try:
        return json.loads(meta.read_text())
    except json.JSONDecodeError as err:
        raise CheckpointError(f"checkpoint config {meta} is not valid JSON ({err})") from None


def load_checkpoint(stem: Path, model: nn.Module, optimizer: torch.optim.Optimizer | None = None,
                    generator: torch.Generator | None = None, averaged: nn.Module | None = None) -> dict:
    """Load weights (and optionally optimizer, RNG state and weight average) in place; returns the JSON info."""
    weights, _ = paths(stem)
    info = read_info(stem)
    if not weights.exists():
        raise CheckpointError(f"checkpoint weights not found: {weights}")
    try:
        tensors = load_file(str(weights))
    except Exception as err:  # safetensors raises its own error types for corrupt files
        raise CheckpointError(f"cannot read checkpoint {weights}: {err}") from None
    state = {k[len("model."):]: v for k, v in tensors.items() if k.startswith("model.")}
    try:
        model.load_state_dict(state)
    except RuntimeError as err:
        raise CheckpointError(f"checkpoint {weights} does not fit this model: {str(err).splitlines()[0]}") from None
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
