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


RUN_FILES = {f"{stem}.{ext}" for stem in ("last", "best") for ext in ("json", "safetensors")}


def check_run_folder(out: Path, task: str) -> None:
    """A training ``--out`` is new, empty, or a run of this same task (which is then resumed); anything else
    is refused before the work starts, so that training never writes into a folder of the user's."""
    out = Path(out)
    if not out.exists():
        if out.is_symlink():
            raise CheckpointError(f"{out}: a broken symbolic link, not a folder")
        return
    if not out.is_dir():
        raise CheckpointError(f"{out}: exists and is not a folder")
    try:
        entries = {p.name for p in out.iterdir()}
    except OSError as err:
        raise CheckpointError(f"{out}: cannot list ({err.strerror})") from None
    foreign = sorted(name for name in entries if name.removesuffix(".part") not in RUN_FILES)
    if foreign:
        raise CheckpointError(f"{out}: holds files that are not a training run's ({', '.join(foreign[:3])}); "
                              f"use a new or empty --out")
    if entries and "last.json" not in entries:
        raise CheckpointError(f"{out}: holds a run without last.json to resume from; use a new or empty --out")
    if entries:
        held = read_info(out / "last")
        if held.get("task") != task:
            raise CheckpointError(f"{out / 'last'} is not a {task} training checkpoint; use another --out")
