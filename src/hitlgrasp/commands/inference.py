"""``hitlgrasp ground`` (a sentence in any image) and ``hitlgrasp export`` (weights for shipping)."""

from __future__ import annotations

import json
from pathlib import Path

import click

from hitlgrasp.commands.common import ensure_writable_file, fail


@click.command("export")
@click.argument("checkpoint", type=click.Path(path_type=Path))
@click.option("--out", required=True, type=click.Path(dir_okay=False, path_type=Path),
              help="Stem of the exported files (OUT.safetensors, OUT.json).")
@click.option("--full-precision", is_flag=True, help="Keep 32-bit floats (default: half precision).")
@click.option("--set", "overrides", multiple=True, metavar="SECTION.KEY=VALUE",
              help="Change a setting in the exported config, e.g. --set model.beam_size=8 (an inference setting "
                   "chosen on val; the exported file must still load). Repeatable.")
@click.option("--average-with", "average_with", multiple=True, type=click.Path(path_type=Path), metavar="CHECKPOINT",
              help="Export the average of CHECKPOINT's weights and this one's (a model soup of runs trained on from "
                   "one start; the config is this one's). Repeatable: a uniform average of all.")
@click.option("--force", is_flag=True, help="Overwrite OUT when it exists.")
def export_command(checkpoint: Path, out: Path, full_precision: bool, overrides: tuple[str, ...],
                   average_with: tuple[Path, ...], force: bool) -> None:
    """Write a checkpoint's weights for shipping: no optimizer or RNG state, half precision by default."""
    from hitlgrasp.config import ConfigError, load_run_config
    from hitlgrasp.engine.checkpoint import CheckpointError, export_weights, paths
    from hitlgrasp.registry import checkpoint_config, load

    try:
        spec, config, stem = checkpoint_config(checkpoint)  # a checkpoint of a registered task, with a usable config
        others = tuple(soup_member(path, spec.name) for path in average_with)
        if overrides:
            config = load_run_config(type(config), base=config.model_dump(mode="json"), overrides=overrides)
        if any(p.exists() for p in paths(out)) and not force:
            fail(f"{out} exists; pass --force to overwrite it")
        for target in paths(out):
            ensure_writable_file(target)
        draft = out.with_name(f".{out.name}.draft")  # checked before it replaces anything
        export_weights(stem, draft, half=not full_precision,
                       config=config.model_dump(mode="json") if overrides else None, average_with=others)
        try:
            if overrides or others:
                load(draft)  # a changed setting that no longer fits the weights is refused here
        except (CheckpointError, ValueError) as err:
            for path in paths(draft):
                path.unlink(missing_ok=True)
            raise CheckpointError(f"with {' '.join(overrides)}: {err}") from None
        dropped = changed_model_settings(out, config.model_dump(mode="json")["model"])
        for source, target in zip(paths(draft), paths(out)):
            source.replace(target)
        written = paths(out)[0]
    except ConfigError as err:
        fail(str(err))
    except CheckpointError as err:
        fail(str(err))
    click.echo(f"wrote {written} ({written.stat().st_size / 1e6:.1f} MB) and {paths(out)[1]}")
    for key, (before, now) in dropped.items():
        was, value = json.dumps(before), json.dumps(now)
        if len(was) + len(value) > 80:  # a fitted table (a beam ranker, say): its name is what matters
            click.echo(f"note: model.{key} differs from the file replaced", err=True)
        else:
            click.echo(f"note: model.{key} is {value}, {was} in the file replaced (--set model.{key}={was} "
                       "keeps it)", err=True)


def soup_member(checkpoint: Path, task: str) -> Path:
    """The stem of a checkpoint to average with one of ``task``; CheckpointError when it is of another task."""
    from hitlgrasp.engine.checkpoint import CheckpointError
    from hitlgrasp.registry import checkpoint_config

    spec, _, stem = checkpoint_config(checkpoint)
    if spec.name != task:
        raise CheckpointError(f"--average-with {checkpoint}: a {spec.name} checkpoint, not {task}")
    return stem


def changed_model_settings(replaced: Path, model: dict) -> dict[str, tuple]:
    """The model settings (before, now) in which the file an export replaces differs from the export: an
    inference setting chosen on val at an earlier export (``--set``) is otherwise lost without a word when
    the next checkpoint is exported from its run config. Nothing when no readable file is replaced."""
    from hitlgrasp.engine.checkpoint import CheckpointError, read_info

    try:
        before = read_info(replaced).get("config", {}).get("model")
    except (CheckpointError, AttributeError):
        return {}
    if not isinstance(before, dict):
        return {}
    return {key: (before[key], value) for key, value in model.items() if key in before and before[key] != value}


@click.command("ground")
@click.argument("image", type=click.Path(path_type=Path))
@click.argument("text")
@click.option("--encoder", type=click.Choice(["bert", "transformer"]), default="bert", show_default=True,
              help="Which committed grounding weights to use.")
@click.option("--checkpoint", type=click.Path(path_type=Path), help="A grounding checkpoint instead.")
@click.option("--no-regions", is_flag=True,
              help="The one-stage model's own box, without choosing among the region detector's regions.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def ground_command(image: Path, text: str, encoder: str, checkpoint: Path | None, no_regions: bool,
                   as_json: bool) -> None:
    """Find the object a sentence means in IMAGE (any image file), or say it is not there."""
    from hitlgrasp.data.images import ImageError, read_image
    from hitlgrasp.engine.checkpoint import CheckpointError
    from hitlgrasp.language.sentences import SentenceError, check_sentence
    from hitlgrasp.language.text_encoders import TextEncoderError
    from hitlgrasp.models.grounding.inference import ground_image, grounding_threshold, region_reader
    from hitlgrasp.paths import DEFAULT_GROUNDING_WEIGHTS
    from hitlgrasp.registry import load

    try:
        check_sentence(text)
        picture = read_image(image)
        loaded = load(checkpoint or DEFAULT_GROUNDING_WEIGHTS[encoder])
        if loaded.spec.name != "grounding":
            fail(f"{checkpoint} is a {loaded.spec.name} checkpoint, not grounding")
        reader = region_reader(loaded.config, not no_regions)
        threshold = grounding_threshold(loaded.config, reader is not None)
        answer = ground_image(loaded.model, picture, text, threshold, reader)
    except (SentenceError, ImageError, CheckpointError, TextEncoderError, ValueError) as err:
        fail(str(err))
    if as_json:
        click.echo(json.dumps(answer))
        return
    if answer["read_as"] != text:
        click.echo(f"read as: {answer['read_as']}")
    if answer["found"]:
        click.echo(f"found: box {answer['box']} (score {answer['score']:.2f})")
    else:
        click.echo(f"not found: {answer['reason']} (score {answer['score']:.2f})")


@click.command("explain")
@click.argument("image", type=click.Path(path_type=Path))
@click.option("--checkpoint", type=click.Path(path_type=Path), help="A captioner checkpoint, not the committed one.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def explain_command(image: Path, checkpoint: Path | None, as_json: bool) -> None:
    """Say which object the robot would pick in IMAGE (any image file) and why, with its confidence."""
    from hitlgrasp.data.images import ImageError, read_image
    from hitlgrasp.engine.checkpoint import CheckpointError
    from hitlgrasp.models.captioner.inference import Explainer
    from hitlgrasp.paths import DEFAULT_CAPTIONER_WEIGHTS

    try:
        picture = read_image(image)
        explanation = Explainer.load(checkpoint or DEFAULT_CAPTIONER_WEIGHTS).explain(picture)
    except (ImageError, CheckpointError, ValueError) as err:
        fail(str(err))
    if as_json:
        click.echo(json.dumps(explanation.to_json()))
    else:
        click.echo(f"{explanation.text} (score {explanation.score:.2f})")
