"""Typed, strict run configuration: one JSON file with ``model``, ``train`` and ``eval`` sections.

Every section is a pydantic model in strict mode that forbids unknown keys, so a typo, a
quoted number or a string "false" stops the run before any work starts, with one line per
problem naming the key. ``--set section.key=value`` overrides any key from the command line.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, ClassVar, TypeVar

from pydantic import BaseModel, ConfigDict, ValidationError

MAX_CONFIG_BYTES = 1 << 20


class ConfigError(ValueError):
    """A configuration that cannot be used; ``str()`` is one line per problem, each naming its key."""


class Section(BaseModel):
    """Base of every config section: strict types, no unknown keys, immutable once built."""

    model_config = ConfigDict(strict=True, extra="forbid", frozen=True)

    def to_json(self) -> dict[str, Any]:
        return self.model_dump(mode="json")


class RunConfig(Section):
    """What one training run or evaluation of a task needs; tasks subclass it with typed sections."""

    model: Section
    train: Section
    eval: Section
    # keys that moved between sections ("model.flip_test": "eval.flip_test"), named in the error for the old place
    moved_keys: ClassVar[dict[str, str]] = {}


R = TypeVar("R", bound=RunConfig)


def _describe(error: dict, cls: type[RunConfig]) -> str:
    key = ".".join(str(part) for part in error["loc"]) or "config"
    if error["type"] == "extra_forbidden":
        moved = cls.moved_keys.get(key)
        return f"{key}: unknown key" + (f" (it is {moved} now)" if moved else "")
    if error["type"] == "missing":
        return f"{key}: missing"
    value = error.get("input")
    shown = f" (got {json.dumps(value)})" if isinstance(value, str | int | float | bool) or value is None else ""
    return f"{key}: {error['msg'][0].lower()}{error['msg'][1:]}{shown}"


def validate_config(cls: type[R], data: dict[str, Any], where: str = "config") -> R:
    """``cls`` built from JSON-like ``data`` (lists become tuples, as JSON would parse them)."""
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: expected a JSON object with 'model', 'train' and 'eval' sections")
    try:
        return cls.model_validate_json(json.dumps(data))
    except ValidationError as err:
        raise ConfigError("\n".join(f"{where}: {_describe(e, cls)}" for e in err.errors())) from None


def read_json_file(path: Path, what: str) -> Any:
    """JSON from a regular file of at most 1 MiB; ConfigError otherwise."""
    path = Path(path)
    try:
        if not path.is_file():
            raise ConfigError(f"{path}: {what} is not a regular file")
        if path.stat().st_size > MAX_CONFIG_BYTES:
            raise ConfigError(f"{path}: {what} is larger than {MAX_CONFIG_BYTES} bytes")
        return json.loads(path.read_bytes().decode("utf-8"))
    except OSError as err:
        raise ConfigError(f"{path}: cannot read {what} ({err.strerror})") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: {what} is not UTF-8 text") from None
    except (json.JSONDecodeError, RecursionError) as err:
        raise ConfigError(f"{path}: {what} is not valid JSON ({err})") from None


def parse_override(text: str) -> tuple[list[str], Any]:
    """``section.key=value`` as (path, value); the value is JSON (``5e-4``, ``false``, ``[1, 2]``, ``null``)
    or, when it is not JSON, the plain string."""
    key, sep, raw = text.partition("=")
    path = [part.strip() for part in key.split(".")]
    if not sep or len(path) < 2 or not all(path):
        raise ConfigError(f"--set {text!r}: expected SECTION.KEY=VALUE, such as train.lr=5e-4")
    try:
        value = json.loads(raw)
    except json.JSONDecodeError:
        value = raw
    return path, value


def apply_overrides(data: dict[str, Any], overrides: list[str] | tuple[str, ...]) -> dict[str, Any]:
    """A copy of ``data`` with each ``--set`` override applied in order."""
    merged = json.loads(json.dumps(data))
    for text in overrides:
        path, value = parse_override(text)
        node = merged
        for part in path[:-1]:
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                raise ConfigError(f"--set {text!r}: {part} is not a section")
            node = child
        node[path[-1]] = value
    return merged


def load_run_config(cls: type[R], path: Path | None = None, overrides: list[str] | tuple[str, ...] = (),
                    base: dict[str, Any] | None = None) -> R:
    """``cls`` from ``base`` (defaults when None), then the file at ``path``, then ``--set`` overrides."""
    data: dict[str, Any] = json.loads(json.dumps(base or {}))
    if path is not None:
        loaded = read_json_file(path, "config")
        if not isinstance(loaded, dict):
            raise ConfigError(f"{path}: expected a JSON object with 'model', 'train' and 'eval' sections")
        for section, values in loaded.items():
            if isinstance(values, dict) and isinstance(data.get(section), dict):
                data[section] = {**data[section], **values}
            else:
                data[section] = values
    return validate_config(cls, apply_overrides(data, overrides), str(path) if path else "config")
