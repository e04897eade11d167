"""What every command shares: one-line user errors, the user's own arguments, output checks."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import NoReturn

import click


def fail(lines: list[str] | str, code: int = 1) -> NoReturn:
    """Print a user error (one line per problem) and exit non-zero, never with a traceback."""
    for line in [lines] if isinstance(lines, str) else lines:
        click.echo(line, err=True)
    sys.exit(code)


# exit codes: 0 done, 1 the input has problems (fail), 2 usage (click), 3 an internal error (a bug)
INTERNAL_ERROR = 3


class RecordingGroup(click.Group):
    """The top-level group. It keeps the user's own arguments, which ``--processes`` hands to torchrun,
    and is the last line of defence: an error of the machine's (a folder that cannot be written, a full
    disk) is one line and exit code 1; an unexpected error one line and exit code 3 (``--debug`` or
    HITLGRASP_DEBUG=1 shows the traceback instead)."""

    def make_context(self, info_name, args, parent=None, **extra):  # type: ignore[override]
        ctx = super().make_context(info_name, list(args), parent=parent, **extra)
        ctx.meta["hitlgrasp.argv"] = list(args)
        return ctx

    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except (click.exceptions.Exit, click.ClickException, click.Abort, SystemExit, KeyboardInterrupt):
            raise
        except OSError as err:  # the machine said no (permissions, a full or read-only disk): not a bug
            if ctx.meta.get("hitlgrasp.debug") or os.environ.get("HITLGRASP_DEBUG"):
                raise
            where = f"{err.filename}: " if err.filename else ""
            click.echo(f"{where}{err.strerror or err}", err=True)
            ctx.exit(1)
        except Exception as err:
            if ctx.meta.get("hitlgrasp.debug") or os.environ.get("HITLGRASP_DEBUG"):
                raise
            message = (str(err).splitlines() or [""])[0][:300]
            click.echo(f"internal error: {type(err).__name__}: {message} (this is a bug; rerun with --debug "
                       f"for the traceback)", err=True)
            ctx.exit(INTERNAL_ERROR)


def user_arguments() -> list[str]:
    return list(click.get_current_context().meta.get("hitlgrasp.argv", sys.argv[1:]))


def ensure_writable_file(path: Path | None) -> None:
    """Refuse an output file that could not be written, before any work is done."""
    if path is None:
        return
    if path.exists() and not path.is_file():
        fail(f"{path}: exists and is not a regular file")
    if not path.parent.is_dir():
        fail(f"{path}: folder {path.parent} does not exist")
    if not os.access(path.parent, os.W_OK):
        fail(f"{path}: folder {path.parent} is not writable")
