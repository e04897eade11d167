"""A checkpoint's file names and JSON side (task, config, progress), readable without torch."""

from __future__ import annotations

from pathlib import Path


class CheckpointError(Exception):
    """A checkpoint that is missing, incomplete or of another model."""


def paths(stem: Path) -> tuple[Path, Path]:
    """(weights, JSON) of a stem or of either file; a stem may hold dots of its own ("run.v2/best")."""
    stem = Path(stem)
    if stem.suffix in (".safetensors", ".json"):
        stem = stem.with_suffix("")
    return stem.with_name(stem.name + ".safetensors"), stem.with_name(stem.name + ".json")


def read_info(stem: Path) -> dict:
    """The checkpoint's JSON object (config, progress); CheckpointError when it is missing or not one."""
    from hitlgrasp.config import ConfigError, read_json_file

    _, meta = paths(stem)
    if not meta.exists():
        raise CheckpointError(f"checkpoint config not found: {meta}")
    try:
        info = read_json_file(meta, "checkpoint config")
    except ConfigError as err:
        raise CheckpointError(str(err)) from None
    if not isinstance(info, dict):
        raise CheckpointError(f"{meta}: checkpoint config is not a JSON object")
    return info
