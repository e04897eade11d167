"""Atomic file writes (a crash never leaves half a file) and bounded reads (a pipe or a huge file never
hangs a reader)."""

from __future__ import annotations

import os
import stat
from collections.abc import Callable
from pathlib import Path


def atomic_write(path: Path, write: Callable[[Path], object]) -> Path:
    """Call ``write(tmp)`` on a sibling temporary file, then move it over ``path`` in one step."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".part")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def atomic_write_text(path: Path, text: str) -> Path:
    return atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


class UnreadableFile(ValueError):
    """A file that is missing, not a regular file, too large or unreadable; ``str()`` is one line."""

    def __init__(self, message: str, missing: bool = False):
        super().__init__(message)
        self.missing = missing


def read_limited(path: Path, limit: int) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes. A named pipe, a device, a folder or a symlink
    loop in a file's place is refused before it is opened, so a reader never blocks or reads forever."""
    path = Path(path)
    try:
        info = path.stat()
    except FileNotFoundError:
        raise UnreadableFile("missing", missing=True) from None
    except OSError as err:
        raise UnreadableFile(f"cannot read ({err.strerror or type(err).__name__})") from None
    if not stat.S_ISREG(info.st_mode):
        raise UnreadableFile("not a regular file")
    if info.st_size > limit:
        raise UnreadableFile(f"{info.st_size} bytes, more than the {limit} this reader accepts")
    try:
        with path.open("rb") as handle:
            data = handle.read(limit + 1)
    except OSError as err:
        raise UnreadableFile(f"cannot read ({err.strerror or type(err).__name__})") from None
    if len(data) > limit:
        raise UnreadableFile(f"more than the {limit} bytes this reader accepts")
    return data


def read_limited_text(path: Path, limit: int) -> str:
    try:
        return read_limited(path, limit).decode("utf-8")
    except UnicodeDecodeError as err:
        raise UnreadableFile(f"not UTF-8 text (byte {err.start})") from None
