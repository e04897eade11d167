"""The ``hitlgrasp`` command: one thin entry point over the package (commands live in ``commands/``)."""

from __future__ import annotations

from pathlib import Path

import click

from hitlgrasp.commands.common import RecordingGroup
from hitlgrasp.commands.data import data
from hitlgrasp.commands.experiment import experiment
from hitlgrasp.commands.inference import explain_command, export_command, ground_command
from hitlgrasp.commands.tasks import evaluate, train


@click.group(cls=RecordingGroup)
@click.version_option(package_name="hitlgrasp")
@click.option("--debug", is_flag=True, help="Show the traceback of an internal error.")
@click.pass_context
def main(ctx: click.Context, debug: bool) -> None:
    """Human-in-the-loop robotic grasping with a language scene representation.

    Exit codes: 0 done, 1 the input has problems (each listed on its own line), 2 usage, 3 an internal error.
    """
    ctx.meta["hitlgrasp.debug"] = debug


for command in (data, train, evaluate, ground_command, explain_command, export_command, experiment):
    main.add_command(command)


@main.command("demo")
@click.option("--out", default=Path("demo_output"), show_default=True,
              type=click.Path(file_okay=False, path_type=Path))
def demo_command(out: Path) -> None:
    """Run the main job on the bundled sample scenes and say what it showed."""
    from hitlgrasp.commands.common import fail
    from hitlgrasp.commands.experiment import AskConfigError
    from hitlgrasp.demo import run_demo
    from hitlgrasp.pipelines.self_check import SelfCheckConfigError

    try:
        run_demo(out)
    except (AskConfigError, SelfCheckConfigError) as err:
        fail(str(err))


if __name__ == "__main__":
    main()
