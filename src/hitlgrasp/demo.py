"""``hitlgrasp demo``: the real loop on the bundled sample scenes, with the committed weights.

For each scene the robot explains which object it will pick (captioner; it may say its next explanation when
the scene graph finds the first one's object hard to grasp) and how sure it is; when it is unsure it asks,
and a simulated person reads the explanation and corrects it when it is wrong; the sentence is grounded to a
box (BERT) and K-GPN grasps that box. Nothing in the loop sees a ground-truth box; the labels are used only
afterwards, to say whether the outcome was right, and to find one more scene, where the robot asks and is
corrected, when none of the first three shows that path.
"""

from __future__ import annotations

from pathlib import Path

import click
from PIL import ImageDraw

from hitlgrasp.commands.experiment import default_ask_policy
from hitlgrasp.data.draw import draw_grasp
from hitlgrasp.data.records import SceneRecord, SceneRecords
from hitlgrasp.data.validate import validate_root
from hitlgrasp.evaluation.caption_eval import judge
from hitlgrasp.paths import SAMPLES
from hitlgrasp.pipelines.ask import SIGNAL_WORDS, AskPolicy
from hitlgrasp.pipelines.planner import Plan, Planner
from hitlgrasp.pipelines.simulated_human import SimulatedHuman
from hitlgrasp.structures.grasp import matches_any

PREDICTED, BOX = (255, 0, 255), (0, 160, 255)


def outcome(plan: Plan, record: SceneRecord, planner: Planner) -> str:
    """Whether the best grasp matches a labelled grasp of a collision-free object (said after the fact)."""
    if not plan.grasps:
        return "no grasp"
    c = planner.parts.grasp_detector(True).config
    sx, sy = c.width / record.scene.width, c.height / record.scene.height
    free = set(record.lvmrd.collision_free)
    truths = [g.scaled(sx, sy) for o in record.scene.objects if o.index in free
              for g in record.scene.grasps_of(o.index)]
    right = matches_any(plan.grasps[0].grasp, truths)
    return "a correct collision-free grasp" if right else "not a labelled free grasp"


def run_scene(planner: Planner, record: SceneRecord, policy: AskPolicy, out: Path) -> Plan:
    image = record.load_image()
    scene = planner.features(image)
    click.echo(f"scene {record.root.name}/{record.image_id}")
    person = SimulatedHuman(record, rate=1.0)
    own = planner.scene_text(scene, "bert")
    right = judge(own.explanation or "", record)[0]
    click.echo(f"  robot says: '{own.explanation}' (sentence probability {own.explanation_score:.2g}; the labels "
               f"say it is {'right' if right else 'wrong'})")
    if own.dropped_explanation:
        click.echo(f"  (it first thought of '{own.dropped_explanation}', but the scene graphs rate that object's "
                   f"graspability below {planner.self_check.threshold:.2f}, so it says its next explanation; "
                   f"graspability {own.graph_score:.2f})")
    plan = planner.ask(scene, person, policy)
    if plan.asked:
        click.echo(f"  the robot is unsure (confidence {plan.confidence:.4f}, {SIGNAL_WORDS[policy.signal]}, below "
                   f"{policy.threshold:.4f}) and asks")
        click.echo(f"  the person types: '{plan.sentence}'" if plan.corrected else "  the person agrees")
    else:
        click.echo(f"  the robot is sure enough (confidence {plan.confidence:.4f}, {SIGNAL_WORDS[policy.signal]}) "
                   "and goes on")
    if plan.box is None:
        click.echo(f"  grounding (bert): '{plan.sentence}' not found (score {plan.grounding_score:.2f}); no k")
    else:
        click.echo(f"  grounding (bert): '{plan.sentence}' -> box {[round(v) for v in plan.box]} "
                   f"(score {plan.grounding_score:.2f})")
    canvas = image.convert("RGB").copy()
    draw = ImageDraw.Draw(canvas)
    if plan.box is not None:
        draw.rectangle(plan.box, outline=BOX, width=2)
    if plan.grasps:
        best = plan.grasps[0]
        c = planner.parts.grasp_detector(True).config
        g = best.grasp.scaled(image.width / c.width, image.height / c.height)
        draw_grasp(draw, g, PREDICTED)
        click.echo(f"  K-GPN grasp: x {g.x:.0f} y {g.y:.0f} theta {g.theta:.0f} w {g.w:.0f} h {g.h:.0f}, "
                   f"score {best.score:.2f}: {outcome(plan, record, planner)}")
    else:
        click.echo("  K-GPN: no grasp")
    picture = out / f"{record.root.name}_{record.image_id}.png"
    canvas.save(picture)
    click.echo(f"  drawn: {picture}")
    return plan


def first_corrected(planner: Planner, records: list[SceneRecord], policy: AskPolicy) -> SceneRecord | None:
    """The first scene where the robot asks and the simulated person corrects it, so that the demo shows that
    path too (the labels choose which scene is shown, never what the loop does in it)."""
    for record in records:
        plan = planner.ask(planner.features(record.load_image()), SimulatedHuman(record, rate=1.0), policy)
        if plan.corrected:
            return record
    return None


def run_demo(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for domain in ("sim", "real"):
        report = validate_root(SAMPLES / domain)
        status = "valid" if report.ok else f"INVALID ({len(report.problems)} problems)"
        click.echo(f"sample {domain}: {report.summary()} - {status}")
    planner, policy = Planner(), default_ask_policy()
    plans = [run_scene(planner, record, policy, out)
             for record in SceneRecords(SAMPLES / "sim", "test")[:2] + SceneRecords(SAMPLES / "sim", "val")[:1]]
    if not any(plan.corrected for plan in plans):
        record = first_corrected(planner, list(SceneRecords(SAMPLES / "sim", "train")), policy)
        if record is not None:
            click.echo("and a bundled scene where the robot asks and the person corrects it:")
            run_scene(planner, record, policy, out)
    click.echo(f"the grounded box in blue, K-GPN's best grasp in magenta. Pictures in {out}/")
