"""The ``hitlgrasp`` command: one thin entry point over the package."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import NoReturn

import click

from hitlgrasp.data.vmrd import DatasetError


def fail(lines: list[str] | str, code: int = 1) -> NoReturn:
    """Print a user error (one line per problem) and exit non-zero, never with a traceback."""
    for line in [lines] if isinstance(lines, str) else lines:
        click.echo(line, err=True)
    sys.exit(code)


class RecordingGroup(click.Group):
    """The top-level group; it keeps the user's own arguments, which ``--processes`` hands to torchrun."""

    def make_context(self, info_name, args, parent=None, **extra):  # type: ignore[override]
        ctx = super().make_context(info_name, list(args), parent=parent, **extra)
        ctx.meta["hitlgrasp.argv"] = list(args)
        return ctx


def user_arguments() -> list[str]:
    return list(click.get_current_context().meta.get("hitlgrasp.argv", sys.argv[1:]))


@click.group(cls=RecordingGroup)
@click.version_option(package_name="hitlgrasp")
def main() -> None:
    """Human-in-the-loop robotic grasping with a language scene representation."""


@main.group()
def data() -> None:
    """Build, generate, check and draw VMRD / L-VMRD datasets."""


@data.command("build-lvmrd")
@click.argument("vmrd_root", type=click.Path(exists=True, file_okay=False, path_type=Path))
@click.option("--out", required=True, type=click.Path(file_okay=False, path_type=Path))
@click.option("--seed", default=0, show_default=True, help="Seeds the splits and the human phrasings.")
def build_lvmrd_command(vmrd_root: Path, out: Path, seed: int) -> None:
    """Turn a VMRD root into L-VMRD (scene graph, surface, descriptions, splits)."""
    from hitlgrasp.data.build import build_lvmrd_root

    try:
        report = build_lvmrd_root(vmrd_root, out, seed)
    except DatasetError as err:
        fail([str(p) for p in err.problems])
    for problem in report.dropped:
        click.echo(f"dropped: {problem}", err=True)
    if not report.built:
        fail("no scene could be built")
    click.echo(f"built {len(report.built)} scenes into {out}; dropped {len(report.dropped_ids)} "
               f"scenes with problems (listed above)")


def parse_size(text: str) -> tuple[int, int]:
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise click.BadParameter(f"expected WIDTHxHEIGHT such as 320x240, got {text!r}") from None
    if not (32 <= width <= 4096 and 32 <= height <= 4096):
        raise click.BadParameter("width and height must be between 32 and 4096")
    return width, height


@data.command("generate")
@click.option("--out", required=True, type=click.Path(file_okay=False, path_type=Path))
@click.option("--scenes", required=True, type=click.IntRange(1, 99999))
@click.option("--seed", default=0, show_default=True, type=int)
@click.option("--domain", default="sim", show_default=True, type=click.Choice(["sim", "real"]),
              help="'real' is a shifted synthetic domain standing in for a physical camera.")
@click.option("--workers", default=1, show_default=True, type=click.IntRange(1, 64))
@click.option("--image-size", default="320x240", show_default=True, help="WIDTHxHEIGHT of the images.")
def generate_command(out: Path, scenes: int, seed: int, domain: str, workers: int, image_size: str) -> None:
    """Generate a synthetic L-VMRD root with pybullet (resumes: scenes already written are kept)."""
    from hitlgrasp.data.synth.generate import GenerateOptions, generate

    width, height = parse_size(image_size)
    try:
        ids = generate(GenerateOptions(out, scenes, seed, domain, width, height), workers=workers)
    except ValueError as err:
        fail(str(err))
    click.echo(f"{len(ids)} {domain} scenes in {out}")


@data.command("heldout-queries")
@click.option("--data", "data_root", required=True, type=click.Path(exists=True, file_okay=False, path_type=Path))
@click.option("--split", default="test", show_default=True, type=click.Choice(["train", "val", "test", "all"]))
@click.option("--out", required=True, type=click.Path(dir_okay=False, path_type=Path))
@click.option("--seed", default=0, show_default=True, type=int)
@click.option("--per-image", default=2, show_default=True, type=click.IntRange(1, 20))
@click.option("--force", is_flag=True, help="Overwrite --out when it exists.")
def heldout_queries_command(data_root: Path, split: str, out: Path, seed: int, per_image: int, force: bool) -> None:
    """Write grounding queries in the held-out phrasing (JSON lines for eval grounding --queries)."""
    import json

    from hitlgrasp.data.heldout_queries import heldout_queries
    from hitlgrasp.data.records import SceneRecords
    from hitlgrasp.files import atomic_write_text

    if out.exists() and not force:
        fail(f"{out} exists; pass --force to overwrite it")
    ensure_writable_file(out)
    try:
        queries = heldout_queries(SceneRecords(data_root, split), seed, per_image)
    except DatasetError as err:
        fail([str(p) for p in err.problems])
    except (OSError, ValueError, KeyError) as err:
        fail(f"{data_root}: cannot read the L-VMRD records ({err})")
    atomic_write_text(out, "".join(json.dumps(q) + "\n" for q in queries))
    absent = sum(q["subject"] is None for q in queries)
    click.echo(f"wrote {len(queries)} queries ({absent} about objects not in the scene) to {out}")


@data.command("validate")
@click.argument("root", type=click.Path(exists=True, file_okay=False, path_type=Path))
def validate_command(root: Path) -> None:
    """Check a VMRD or L-VMRD root; exit 0 with a summary line, or list every problem."""
    from hitlgrasp.data.validate import validate_root

    report = validate_root(root)
    if not report.ok:
        fail([str(p) for p in report.problems] + [f"INVALID: {len(report.problems)} problems"])
    click.echo(f"OK: {report.summary()}")


@data.command("show")
@click.argument("root", type=click.Path(exists=True, file_okay=False, path_type=Path))
@click.argument("image_id")
@click.option("--out", required=True, type=click.Path(dir_okay=False, path_type=Path))
def show_command(root: Path, image_id: str, out: Path) -> None:
    """Draw boxes, classes, relations and grasp rectangles of one image."""
    from hitlgrasp.data.draw import save_render
    from hitlgrasp.data.lvmrd import lvmrd_path, read_lvmrd
    from hitlgrasp.data.vmrd import image_path, read_scene

    try:
        scene = read_scene(root, image_id)
    except DatasetError as err:
        fail([str(p) for p in err.problems])
    except FileNotFoundError:
        fail(f"{root}: no image {image_id!r}")
    lvmrd = read_lvmrd(root, image_id) if lvmrd_path(root, image_id).exists() else None
    if lvmrd is None:
        from hitlgrasp.data.lvmrd import build_lvmrd

        lvmrd = build_lvmrd(scene)
    try:
        save_render(image_path(root, image_id), scene, lvmrd, out)
    except (OSError, ValueError) as err:
        fail(f"cannot draw {image_id}: {err}")
    click.echo(f"wrote {out}")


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


SET_HELP = "Override any config key: SECTION.KEY=VALUE with a JSON value, e.g. --set train.lr=5e-4 (repeatable)."


def make_train_command(spec) -> click.Command:
    def run(data_root: Path, config_file: Path | None, out: Path, overrides: tuple[str, ...], quiet: bool,
            processes: int) -> None:
        from hitlgrasp.config import ConfigError, load_run_config
        from hitlgrasp.engine import distributed
        from hitlgrasp.engine.checkpoint import CheckpointError
        from hitlgrasp.engine.trainer import Trainer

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


@main.group(cls=TaskGroup, make_command=make_train_command)
def train() -> None:
    """Train a registered model (resumes from OUT/last when it exists)."""


@main.group("eval", cls=TaskGroup, make_command=make_eval_command)
def evaluate() -> None:
    """Evaluate a registered model's checkpoint."""


@main.command("export")
@click.argument("checkpoint", type=click.Path(path_type=Path))
@click.option("--out", required=True, type=click.Path(dir_okay=False, path_type=Path),
              help="Stem of the exported files (OUT.safetensors, OUT.json).")
@click.option("--full-precision", is_flag=True, help="Keep 32-bit floats (default: half precision).")
@click.option("--force", is_flag=True, help="Overwrite OUT when it exists.")
def export_command(checkpoint: Path, out: Path, full_precision: bool, force: bool) -> None:
    """Write a checkpoint's weights for shipping: no optimizer or RNG state, half precision by default."""
    from hitlgrasp.engine.checkpoint import CheckpointError, export_weights, paths
    from hitlgrasp.registry import checkpoint_config

    try:
        _, _, stem = checkpoint_config(checkpoint)  # a checkpoint of a registered task, with a usable config
        if any(p.exists() for p in paths(out)) and not force:
            fail(f"{out} exists; pass --force to overwrite it")
        written = export_weights(stem, out, half=not full_precision)
    except CheckpointError as err:
        fail(str(err))
    click.echo(f"wrote {written} ({written.stat().st_size / 1e6:.1f} MB) and {paths(out)[1]}")


@main.command("ground")
@click.argument("image", type=click.Path(path_type=Path))
@click.argument("text")
@click.option("--encoder", type=click.Choice(["bert", "transformer"]), default="bert", show_default=True,
              help="Which committed grounding weights to use.")
@click.option("--checkpoint", type=click.Path(path_type=Path), help="A grounding checkpoint instead.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def ground_command(image: Path, text: str, encoder: str, checkpoint: Path | None, as_json: bool) -> None:
    """Find the object a sentence means in IMAGE (any image file), or say it is not there."""
    import json

    from hitlgrasp.engine.checkpoint import CheckpointError
    from hitlgrasp.language.sentences import SentenceError, check_sentence
    from hitlgrasp.language.text_encoders import TextEncoderError
    from hitlgrasp.models.grounding.inference import ImageError, ground_image, read_image
    from hitlgrasp.paths import DEFAULT_GROUNDING_WEIGHTS
    from hitlgrasp.registry import load

    try:
        check_sentence(text)
        picture = read_image(image)
        loaded = load(checkpoint or DEFAULT_GROUNDING_WEIGHTS[encoder])
        if loaded.spec.name != "grounding":
            fail(f"{checkpoint} is a {loaded.spec.name} checkpoint, not grounding")
        answer = ground_image(loaded.model, picture, text, loaded.config.eval.threshold)
    except (SentenceError, ImageError, CheckpointError, TextEncoderError) as err:
        fail(str(err))
    if as_json:
        click.echo(json.dumps(answer))
    elif answer["found"]:
        click.echo(f"found: box {answer['box']} (score {answer['score']:.2f})")
    else:
        click.echo(f"not found: {answer['reason']} (score {answer['score']:.2f})")


@main.command("demo")
@click.option("--out", default=Path("demo_output"), show_default=True,
              type=click.Path(file_okay=False, path_type=Path))
def demo_command(out: Path) -> None:
    """Run the main job on the bundled sample scenes and say what it showed."""
    from hitlgrasp.demo import run_demo

    run_demo(out)


if __name__ == "__main__":
    main()
