"""Reading a setting chosen on validation from its JSON file (no torch here: the command line reads them on start).

The robot's self-check and the asking robot's operating point are each a small JSON file in ``configs/``. Without
the file the robot falls back to the paper's behaviour; a file that is there but malformed is an error naming it,
never a robot that silently stops checking itself or never asks.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

Setting = TypeVar("Setting")


def read_setting(path: Path, make: Callable[[dict], Setting], fallback: Setting, what: str,
                 error: type[ValueError]) -> Setting:
    """``make(the file's JSON object)``, or ``fallback`` without the file; ``error`` ("PATH: not WHAT (...)") when
    the file cannot be read or ``make`` refuses what it holds."""
    if not path.exists():
        return fallback
    try:
        return make(json.loads(path.read_text()))
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as err:
        raise error(f"{path}: not {what} ({type(err).__name__}: {err})") from err
