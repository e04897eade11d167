"""``hitlgrasp train TASK`` and ``hitlgrasp eval TASK``, built from the task registry."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from hitlgrasp.commands.common import ensure_writable_file, fail, user_arguments
from hitlgrasp.data.vmrd import DatasetError


def relaunch_under_torchrun(processes: int, args: list[str]) -> int:
    """Run ``hitlgrasp ARGS`` as ``processes`` data-parallel processes on this machine; their exit status.
    torchrun gives each one thread, which on a CPU trains faster than one process with all threads."""
    import subprocess

    return subprocess.call([sys.executable, "-m", "torch.distributed.run", "--standalone",
                            f"--nproc_per_node={processes}", "-m", "hitlgrasp.cli", *args])


class TaskGroup(click.Group):
    """``train`` and ``eval``: one subcommand per registered task, built on first use."""

    def __init__(self, *args, make_command, **kwargs):
        super().__init__(*args, **kwargs)
        self.make_command = make_command

    def list_commands(self, ctx: click.Context) -> list[str]:
        from hitlgrasp.registry import tasks

        return list(tasks())

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        from hitlgrasp.registry import tasks

        spec = tasks().get(name)
        return self.make_command(spec) if spec else None


SET_HELP = "Override any config key: SECTION.KEY=VALUE with a JSON value, e.g. --set train.lr=5e-4 (repeatable)."


def make_train_command(spec) -> click.Command:
    def run(data_root: Path, config_file: Path | None, out: Path, overrides: tuple[str, ...], quiet: bool,
            processes: int) -> None:
        from hitlgrasp.config import ConfigError, load_run_config
        from hitlgrasp.engine import distributed
        from hitlgrasp.engine.checkpoint import CheckpointError
        from hitlgrasp.engine.checkpoint_info import check_run_folder
        from hitlgrasp.engine.trainer import Trainer

        try:
            check_run_folder(out, spec.name)
        except CheckpointError as err:
            fail(str(err))
        try:
            config = load_run_config(spec.config_class, config_file, overrides)
            task, train_set = spec.training(config, data_root)
        except ConfigError as err:
            fail(str(err).splitlines())
        except DatasetError as err:
            fail([str(p) for p in err.problems])
        if len(train_set) == 0:
            fail(f"{data_root}: the train split is empty")
        if processes > 1 and distributed.world_size() == 1:
            sys.exit(relaunch_under_torchrun(processes, user_arguments()))
        try:
            info = Trainer(task, train_set, out, progress=not quiet).fit()
        except CheckpointError as err:
            fail(str(err))
        if distributed.is_main():
            click.echo(f"trained {info['global_step']} steps in {info['train_seconds'] / 60:.1f} min; "
                       f"best {info['metric']} {info['best_metric']}; checkpoints in {out}")

    params = [
        click.Option(["--data", "data_root"], required=True,
                     type=click.Path(exists=True, file_okay=False, path_type=Path)),
        click.Option(["--config", "config_file"], type=click.Path(exists=True, dir_okay=False, path_type=Path),
                     help="JSON with 'model', 'train' and 'eval' sections; keys left out take their defaults."),
        click.Option(["--out"], required=True, type=click.Path(file_okay=False, path_type=Path)),
        click.Option(["--set", "overrides"], multiple=True, metavar="SECTION.KEY=VALUE", help=SET_HELP),
        click.Option(["--quiet"], is_flag=True, help="No progress bar."),
        click.Option(["--processes"], type=click.IntRange(1), default=1, show_default=True,
                     help="Data-parallel processes of one thread each (runs itself under torchrun, gloo); "
                          "each takes the configured batch size."),
    ]
    return click.Command(spec.name, callback=run, params=params, short_help=spec.summary,
                         help=f"Train the {spec.name} task (resumes from OUT/last when it exists). {spec.summary}")


def make_eval_command(spec) -> click.Command:
    def run(data_root: Path, split: str, checkpoint: Path | None, json_out: Path | None, limit: int | None,
            overrides: tuple[str, ...], **options) -> None:
        import json

        from hitlgrasp.config import ConfigError, apply_overrides, validate_config
        from hitlgrasp.engine.checkpoint import CheckpointError
        from hitlgrasp.registry import EvalRequest, load

        ensure_writable_file(json_out)
        not_eval = [o for o in overrides if not o.startswith("eval.")]
        if not_eval:
            fail(f"--set {not_eval[0]!r}: evaluation can only change the eval section (eval.KEY=VALUE)")
        checkpoint = checkpoint or spec.default_checkpoint(options)
        if checkpoint is None:
            fail(f"no committed weights for {spec.name}; pass --checkpoint")
        try:
            loaded = load(checkpoint)
            if loaded.spec.name != spec.name:
                fail(f"{checkpoint} is a {loaded.spec.name} checkpoint, not {spec.name}")
            config = validate_config(spec.config_class, apply_overrides(loaded.config.to_json(), overrides),
                                     "--set")
            report = spec.evaluate(loaded.model, config, EvalRequest(data_root, split, limit, options))
        except (CheckpointError, ConfigError) as err:
            fail(str(err).splitlines())
        except DatasetError as err:
            fail([str(p) for p in err.problems])
        except ValueError as err:
            fail(f"{checkpoint}: {err}")
        for line in report.lines:
            click.echo(line)
        if json_out:
            record = report.metrics | {"task": spec.name, "split": split, "checkpoint": str(checkpoint)}
            json_out.write_text(json.dumps(record, indent=1))

    params = [
        click.Option(["--data", "data_root"], required=True,
                     type=click.Path(exists=True, file_okay=False, path_type=Path)),
        click.Option(["--split"], default="test", show_default=True,
                     type=click.Choice(["train", "val", "test", "all"])),
        click.Option(["--checkpoint"], type=click.Path(path_type=Path),
                     help="Checkpoint stem, .safetensors/.json file or training folder; default: the committed "
                          "weights."),
        click.Option(["--json", "json_out"], type=click.Path(dir_okay=False, path_type=Path),
                     help="Also write the figures to this JSON file."),
        click.Option(["--limit"], type=click.IntRange(1), help="Score only the first N images of the split."),
        click.Option(["--set", "overrides"], multiple=True, metavar="eval.KEY=VALUE",
                     help="Override a key of the checkpoint's eval section (repeatable)."),
        *spec.eval_options(),
    ]
    return click.Command(spec.name, callback=run, params=params, short_help=spec.summary,
                         help=f"Evaluate a {spec.name} checkpoint. {spec.summary}")


@click.group(cls=TaskGroup, make_command=make_train_command)
def train() -> None:
    """Train a registered model (resumes from OUT/last when it exists)."""


@click.group("eval", cls=TaskGroup, make_command=make_eval_command)
def evaluate() -> None:
    """Evaluate a registered model's checkpoint."""
