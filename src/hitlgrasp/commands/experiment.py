"""``hitlgrasp experiment table1`` and ``hitlgrasp experiment intervention-curve``."""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import click

from hitlgrasp.commands.common import fail
from hitlgrasp.paths import CONFIGS
from hitlgrasp.pipelines.ask import SIGNALS, AskPolicy
from hitlgrasp.pipelines.setting_files import read_setting

ASK_CONFIG = CONFIGS / "ask.json"


class AskConfigError(ValueError):
    """``configs/ask.json`` is there but is not an asking point."""


def default_ask_policy() -> AskPolicy:
    """The asking robot's operating point (``configs/ask.json``, chosen on validation); never asking without the
    file. A file that is there but malformed is an error naming it, not a robot that silently never asks."""
    return read_setting(ASK_CONFIG, lambda setting: AskPolicy(str(setting["signal"]), float(setting["threshold"]),
                                                             setting.get("graphs", ())),
                        AskPolicy(), "an asking point", AskConfigError)


def prepare_out(out: Path, names: tuple[str, ...], force: bool) -> list[Path]:
    """The output files in OUT (created if missing); refuses to overwrite any of them without --force."""
    if out.exists() and not out.is_dir():
        fail(f"{out}: exists and is not a folder")
    targets = [out / name for name in names]
    existing = [t for t in targets if t.exists()]
    if existing and not force:
        fail(f"{existing[0]} exists; pass --force to overwrite it")
    out.mkdir(parents=True, exist_ok=True)
    return targets


def common_options(command):
    for option in reversed([
        click.option("--data", "data_root", required=True, type=click.Path(exists=True, file_okay=False,
                                                                            path_type=Path)),
        click.option("--split", default="test", show_default=True, type=click.Choice(["train", "val", "test"])),
        click.option("--protocol", default="any-free", show_default=True, type=click.Choice(["any-free", "target"]),
                     help="any-free: a grasp of any collision-free object counts; target: only the scene's "
                          "designated target object's."),
        click.option("--out", required=True, type=click.Path(path_type=Path)),
        click.option("--seed", default=0, show_default=True, help="Seed of the simulated person."),
        click.option("--limit", type=click.IntRange(1), help="Only the first N scenes of the split."),
        click.option("--force", is_flag=True, help="Overwrite this command's files in OUT."),
        click.option("--quiet", is_flag=True, help="No progress bar."),
        click.option("--own-grounding-encoder", "own_encoder", is_flag=True,
                     help="The grounding model runs its own image encoder instead of reading the region "
                          "detector's pyramid (slower; exact at the image's bottom edge)."),
        click.option("--own-grounding-box", "own_box", is_flag=True,
                     help="The grounding model's own box, without choosing among the region detector's regions."),
        click.option("--no-self-check", "no_self_check", is_flag=True,
                     help="The robot says its first explanation, without checking its object with the scene graph "
                          "(configs/self_check.json), as the paper's robot does."),
    ]):
        command = option(command)
    return command


def experiment_planner(own_encoder: bool, own_box: bool, no_self_check: bool):
    """The pipelines as the common options set them up (the committed parts, self-check and all, by default)."""
    from hitlgrasp.pipelines.parts import Parts
    from hitlgrasp.pipelines.planner import Planner
    from hitlgrasp.pipelines.self_check import SelfCheck

    return Planner(Parts(share_encoder=not own_encoder, grounding_regions=not own_box),
                   self_check=SelfCheck() if no_self_check else None)


@click.group()
def experiment() -> None:
    """The paper's experiments, from the committed weights."""


@experiment.command("table1")
@common_options
@click.option("--intervention-rate", default=1.0, show_default=True, type=click.FloatRange(0, 1),
              help="Share of wrong explanations the simulated person corrects.")
@click.option("--ask-signal", type=click.Choice(SIGNALS),
              help="What SceneText-Ask-BERT reads as its confidence (default: configs/ask.json, chosen on validation).")
@click.option("--ask-threshold", type=click.FloatRange(0, 1),
              help="SceneText-Ask-BERT asks below this confidence (default: configs/ask.json, chosen on validation).")
@click.option("--ask-graph", "ask_graphs", multiple=True,
              help="A scene-graph file (stem in weights/, or an absolute path) whose graspability the graph "
                   "signals average; repeatable (default: configs/ask.json's).")
def table1_command(data_root: Path, split: str, protocol: str, out: Path, seed: int, limit: int | None,
                   force: bool, quiet: bool, own_encoder: bool, own_box: bool, no_self_check: bool,
                   intervention_rate: float,
                   ask_signal: str | None, ask_threshold: float | None, ask_graphs: tuple[str, ...]) -> None:
    """Every pipeline of the paper's Table 1 (and the asking robot) on one split: OUT/table1.md and .json,
    the asking robot's curve OUT/ask_curve.png; on val also OUT/ask.json, the asking robot's operating point."""
    from hitlgrasp.data.vmrd import DatasetError
    from hitlgrasp.engine.checkpoint import CheckpointError
    from hitlgrasp.experiments.plots import plot_ask_curve
    from hitlgrasp.experiments.table1 import markdown, outcomes, table

    names = ("table1.md", "table1.json", "ask_curve.png") + (("ask.json",) if split == "val" else ())
    targets = prepare_out(out, names, force)
    try:
        default = default_ask_policy()
        policy = AskPolicy(ask_signal or default.signal, default.threshold if ask_threshold is None else ask_threshold,
                           ask_graphs or default.graphs)
        planner = experiment_planner(own_encoder, own_box, no_self_check)
        found = list(outcomes(planner, data_root, split, protocol, intervention_rate, seed, policy, limit, not quiet))
        result = table(found, protocol, intervention_rate, policy)
    except (DatasetError, CheckpointError) as err:
        fail([str(p) for p in err.problems] if isinstance(err, DatasetError) else str(err))
    except ValueError as err:
        fail(str(err))
    result |= {"split": split, "data": str(data_root), "seed": seed, "self_check": asdict(planner.self_check)}
    targets[0].write_text(markdown(result))
    targets[1].write_text(json.dumps(result, indent=1))
    plot_ask_curve(result, targets[2])
    if split == "val":
        best = result["ask_best_policy"]
        point = result["ask_operating_points"][best["signal"]]
        targets[3].write_text(json.dumps({
            "signal": best["signal"], "threshold": best["threshold"], "graphs": list(policy.graphs),
            "chosen_on": f"{data_root} val", "asked_percent": point["asked_percent"], "R@1": point["R@1"],
            "full_intervention_R@1": result["rows"]["SceneText-Interv-BERT"]["R@1"]}, indent=1))
    click.echo(markdown(result))


@experiment.command("intervention-curve")
@common_options
@click.option("--k", default="5", show_default=True, type=click.Choice(["1", "3", "5", "10"]),
              help="F1 from P@k and R@k (the metric's cut-offs).")
def curve_command(data_root: Path, split: str, protocol: str, out: Path, seed: int, limit: int | None, force: bool,
                  quiet: bool, own_encoder: bool, own_box: bool, no_self_check: bool, k: str) -> None:
    """F1 of SceneText-BERT and SceneText-Interv-BERT at intervention rates 0, 25, 50, 75 and 100%:
    OUT/intervention_curve.md, .json and .png."""
    from hitlgrasp.data.vmrd import DatasetError
    from hitlgrasp.engine.checkpoint import CheckpointError
    from hitlgrasp.experiments.intervention_curve import curve_markdown, intervention_curve
    from hitlgrasp.experiments.plots import plot_intervention_curve

    md, js, png = prepare_out(out, ("intervention_curve.md", "intervention_curve.json", "intervention_curve.png"),
                              force)
    try:
        planner = experiment_planner(own_encoder, own_box, no_self_check)
        result = intervention_curve(planner, data_root, split, int(k), seed, protocol, limit, not quiet)
    except (DatasetError, CheckpointError) as err:
        fail([str(p) for p in err.problems] if isinstance(err, DatasetError) else str(err))
    except ValueError as err:
        fail(str(err))
    md.write_text(curve_markdown(result))
    js.write_text(json.dumps(result, indent=1))
    plot_intervention_curve(result, png)
    click.echo(curve_markdown(result))
