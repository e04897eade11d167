"""``hitlgrasp data ...``: build, generate, check and draw VMRD / L-VMRD datasets."""

from __future__ import annotations

from pathlib import Path

import click

from hitlgrasp.commands.common import ensure_writable_file, fail
from hitlgrasp.data.vmrd import DatasetError


@click.group()
def data() -> None:
    """Build, generate, check and draw VMRD / L-VMRD datasets."""


@data.command("build-lvmrd")
@click.argument("vmrd_root", type=click.Path(exists=True, file_okay=False, path_type=Path))
@click.option("--out", required=True, type=click.Path(file_okay=False, path_type=Path))
@click.option("--seed", default=0, show_default=True, help="Seeds the splits and the human phrasings.")
@click.option("--overwrite", is_flag=True, help="Write into --out even though it already holds files.")
def build_lvmrd_command(vmrd_root: Path, out: Path, seed: int, overwrite: bool) -> None:
    """Turn a VMRD root into L-VMRD (scene graph, surface, descriptions, splits)."""
    from hitlgrasp.data.build import build_lvmrd_root

    if out.exists() and (not out.is_dir() or any(out.iterdir())) and not overwrite:
        fail(f"{out} already exists and is not empty; use another --out, or --overwrite to write into it")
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
@click.option("--phrasing", default="heldout", show_default=True, type=click.Choice(["heldout", "dev"]),
              help="heldout: to report; dev: the development phrasing, to choose between models.")
@click.option("--force", is_flag=True, help="Overwrite --out when it exists.")
def heldout_queries_command(data_root: Path, split: str, out: Path, seed: int, per_image: int, phrasing: str,
                            force: bool) -> None:
    """Write grounding queries in a phrasing training never sees (JSON lines for eval grounding --queries)."""
    import json

    from hitlgrasp.data.heldout_queries import heldout_queries
    from hitlgrasp.data.records import SceneRecords
    from hitlgrasp.files import atomic_write_text

    if out.exists() and not force:
        fail(f"{out} exists; pass --force to overwrite it")
    ensure_writable_file(out)
    try:
        queries = heldout_queries(SceneRecords(data_root, split), seed, per_image, phrasing)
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
@click.option("--force", is_flag=True, help="Overwrite --out when it exists (never a file inside ROOT).")
def show_command(root: Path, image_id: str, out: Path, force: bool) -> None:
    """Draw boxes, classes, relations and grasp rectangles of one image."""
    if out.resolve().is_relative_to(root.resolve()):
        fail(f"{out} is inside the dataset {root}; write the drawing elsewhere")
    if out.exists() and not force:
        fail(f"{out} exists; pass --force to overwrite it")
    ensure_writable_file(out)
    from hitlgrasp.data.draw import save_render
    from hitlgrasp.data.lvmrd import lvmrd_path, read_lvmrd
    from hitlgrasp.data.vmrd import image_path, read_scene

    try:
        scene = read_scene(root, image_id)
    except DatasetError as err:
        fail([str(p) for p in err.problems])
    except FileNotFoundError:
        fail(f"{root}: no image {image_id!r}")
    try:
        lvmrd = read_lvmrd(root, image_id) if lvmrd_path(root, image_id).exists() else None
    except ValueError as err:
        fail(f"{lvmrd_path(root, image_id)}: malformed L-VMRD file ({err})")
    if lvmrd is None:
        from hitlgrasp.data.lvmrd import build_lvmrd

        lvmrd = build_lvmrd(scene)
    try:
        save_render(image_path(root, image_id), scene, lvmrd, out)
    except (OSError, ValueError) as err:
        fail(f"cannot draw {image_id}: {err}")
    click.echo(f"wrote {out}")
