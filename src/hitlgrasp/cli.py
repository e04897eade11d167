"""The ``hitlgrasp`` command: one thin entry point over the package."""

from __future__ import annotations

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


def relaunch_under_torchrun(processes: int, args: list[str]) -> int:
    """Run ``hitlgrasp ARGS`` as ``processes`` data-parallel processes on this machine; their exit status.
    torchrun gives each one thread, which on a CPU trains faster than one process with all threads."""
    import subprocess

    return subprocess.call([sys.executable, "-m", "torch.distributed.run", "--standalone",
                            f"--nproc_per_node={processes}", "-m", "hitlgrasp.cli", *args])


@click.group()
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
    from hitlgrasp.data.lvmrd import read_lvmrd
    from hitlgrasp.data.vmrd import image_path, read_scene

    try:
        scene = read_scene(root, image_id)
    except DatasetError as err:
        fail([str(p) for p in err.problems])
    except FileNotFoundError:
        fail(f"{root}: no image {image_id!r}")
    lvmrd = read_lvmrd(root, image_id) if (root / "LVMRD" / f"{image_id}.json").exists() else None
    if lvmrd is None:
        from hitlgrasp.data.lvmrd import build_lvmrd

        lvmrd = build_lvmrd(scene)
    try:
        save_render(image_path(root, image_id), scene, lvmrd, out)
    except (OSError, ValueError) as err:
        fail(f"cannot draw {image_id}: {err}")
    click.echo(f"wrote {out}")


@main.group()
def train() -> None:
    """Train models (resumes from OUT/last when it exists)."""


@main.group("eval")
def evaluate() -> None:
    """Evaluate trained models."""


@train.command("grasp")
@click.option("--data", "data_root", required=True, type=click.Path(exists=True, file_okay=False, path_type=Path))
@click.option("--config", "config_file", type=click.Path(exists=True, dir_okay=False, path_type=Path),
              help="JSON with 'model' (GraspDetectorConfig) and 'train' (TrainSettings) sections.")
@click.option("--out", required=True, type=click.Path(file_okay=False, path_type=Path))
@click.option("--quiet", is_flag=True, help="No progress bar.")
@click.option("--processes", type=click.IntRange(1), default=1, show_default=True,
              help="Data-parallel processes of one thread each (runs itself under torchrun, gloo); "
                   "each takes the configured batch size.")
def train_grasp_command(data_root: Path, config_file: Path | None, out: Path, quiet: bool, processes: int) -> None:
    """Train the K-GPN grasp detector (or End2End with "use_k": false)."""
    from hitlgrasp.data.grasp_dataset import GraspDataset
    from hitlgrasp.engine import distributed
    from hitlgrasp.engine.trainer import Trainer, TrainSettings
    from hitlgrasp.models.grasp_detector import GraspDetectorConfig
    from hitlgrasp.models.grasp_detector.io import read_run_config
    from hitlgrasp.models.grasp_detector.training import GraspTask

    try:
        model_overrides, train_settings = read_run_config(config_file)
        config = GraspDetectorConfig.from_json(model_overrides)
        settings = TrainSettings.from_json(train_settings)
        train_set = GraspDataset(data_root, "train", config.width, config.height, flip=True)
        val_set = GraspDataset(data_root, "val", config.width, config.height)
    except (ValueError, TypeError) as err:
        fail(f"bad configuration: {err}")
    except DatasetError as err:
        fail([str(p) for p in err.problems])
    if len(train_set) == 0:
        fail(f"{data_root}: the train split is empty")
    if processes > 1 and distributed.world_size() == 1:
        sys.exit(relaunch_under_torchrun(processes, ["train", "grasp", "--data", str(data_root), "--out", str(out)]
                                         + (["--config", str(config_file)] if config_file else [])
                                         + (["--quiet"] if quiet else [])))
    info = Trainer(GraspTask(config, val_set), train_set, out, settings, progress=not quiet).fit()
    if distributed.is_main():
        click.echo(f"trained {info['global_step']} steps in {info['train_seconds'] / 60:.1f} min; "
                   f"best {info['metric']} {info['best_metric']}; checkpoints in {out}")


@evaluate.command("grasp")
@click.option("--data", "data_root", required=True, type=click.Path(exists=True, file_okay=False, path_type=Path))
@click.option("--split", default="test", show_default=True, type=click.Choice(["train", "val", "test", "all"]))
@click.option("--checkpoint", type=click.Path(path_type=Path),
              help="Checkpoint stem or .safetensors file; default: the committed weights for the mode.")
@click.option("--mode", required=True, type=click.Choice(["oracle", "end2end"]))
@click.option("--json", "json_out", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--limit", type=click.IntRange(1), help="Score only the first N images of the split.")
@click.option("--any-free", is_flag=True,
              help="end2end only: also count a grasp on any collision-free object, not just the target.")
@click.option("--flip-test/--no-flip-test", default=None,
              help="Average each region over the image and its mirror image, or not; default: as the checkpoint's "
                   "config says.")
def eval_grasp_command(data_root: Path, split: str, checkpoint: Path | None, mode: str, json_out: Path | None,
                       limit: int | None, any_free: bool, flip_test: bool | None) -> None:
    """R@1..10 and P@1..10 (percent) of the grasp detector, scored on each image's target object."""
    import json

    from hitlgrasp.data.grasp_dataset import GraspDataset
    from hitlgrasp.engine.checkpoint import CheckpointError
    from hitlgrasp.evaluation.grasp_eval import evaluate_grasps
    from hitlgrasp.evaluation.metrics import KS
    from hitlgrasp.models.grasp_detector.io import load_detector
    from hitlgrasp.paths import DEFAULT_GRASP_WEIGHTS

    checkpoint = checkpoint or DEFAULT_GRASP_WEIGHTS[mode]
    try:
        model = load_detector(checkpoint)
        dataset = GraspDataset(data_root, split, model.config.width, model.config.height)
    except CheckpointError as err:
        fail(str(err))
    except DatasetError as err:
        fail([str(p) for p in err.problems])
    if mode == "oracle" and not model.config.use_k:
        fail(f"{checkpoint} is an End2End model (no k); use --mode end2end or a K-GPN checkpoint")
    if flip_test is not None:
        model.config.flip_test = flip_test
    count = min(limit or len(dataset), len(dataset))
    try:
        metrics = evaluate_grasps(model, (dataset[i] for i in range(count)), mode, progress=True, total=count,
                                  any_free=any_free)
    except ValueError as err:
        fail(str(err))
    keys = [f"R@{k}" for k in KS] + [f"P@{k}" for k in KS]
    scored = "any collision-free object" if any_free else "the target object"
    flipped = ", test-time flip" if model.config.flip_test else ""
    click.echo(f"{mode} on {data_root} {split}, scored on {scored}{flipped}: {int(metrics['images'])} images "
               f"({int(metrics['skipped'])} without a collision-free object with grasps)")
    click.echo("  ".join(f"{k} {metrics[k]:.1f}" for k in keys))
    if json_out:
        json_out.write_text(json.dumps({k: round(metrics[k], 2) for k in keys} |
                                       {"images": int(metrics["images"]), "mode": mode, "split": split,
                                        "any_free": any_free, "flip_test": model.config.flip_test,
                                        "checkpoint": str(checkpoint)}, indent=1))


@main.command("demo")
@click.option("--out", default=Path("demo_output"), show_default=True,
              type=click.Path(file_okay=False, path_type=Path))
def demo_command(out: Path) -> None:
    """Run the main job on the bundled sample scenes and say what it showed."""
    from hitlgrasp.demo import run_demo

    run_demo(out)


if __name__ == "__main__":
    main()
