"""``hitlgrasp demo``: the most complete thing that works on the bundled sample scenes."""

from __future__ import annotations

from pathlib import Path

import click
import torch
from PIL import ImageDraw

from hitlgrasp.data.draw import draw_grasp, render_scene
from hitlgrasp.data.grasp_dataset import grasp_sample
from hitlgrasp.data.records import SceneRecord, SceneRecords
from hitlgrasp.data.validate import validate_root
from hitlgrasp.evaluation.metrics import box_iou
from hitlgrasp.language.checker import DescriptionError, check_description
from hitlgrasp.models.grounding.inference import ground_image
from hitlgrasp.paths import DEFAULT_GRASP_WEIGHTS, DEFAULT_GROUNDING_WEIGHTS, SAMPLES
from hitlgrasp.registry import LoadedModel, load
from hitlgrasp.structures.grasp import matches_any

PREDICTED = (255, 0, 255)
RELATION_TEXT = {"on": "on", "under": "under", "left": "left of", "right": "right of"}


def load_committed(stem: Path) -> LoadedModel | None:
    """Committed weights, or None when they have not been trained yet."""
    return load(stem) if stem.with_suffix(".json").exists() else None


def ground_correction(grounder: LoadedModel, record: SceneRecord, text: str, subject: int) -> list[float] | None:
    """Ground a person's sentence with the committed grounding model; the box (image pixels) or None."""
    answer = ground_image(grounder.model, record.load_image(), text, grounder.config.eval.threshold)
    if not answer["found"]:
        click.echo(f"  grounding ({grounder.config.model.encoder}): not found (score {answer['score']:.2f})")
        return None
    overlap = box_iou(answer["box"], list(record.scene.object(subject).box))
    click.echo(f"  grounding ({grounder.config.model.encoder}): box {[round(v) for v in answer['box']]}, score "
               f"{answer['score']:.2f}, IoU {overlap:.2f} with the {record.scene.object(subject).name}'s box")
    return answer["box"]


def grasp_on(detector: LoadedModel, record: SceneRecord, k_box: list[float], subject: int, how: str,
             canvas) -> None:
    """K-GPN's best grasp with ``k_box`` (image pixels) as k, judged against the subject's labelled grasps."""
    width, height = detector.config.model.width, detector.config.model.height
    sample = grasp_sample(record, width, height)
    sx, sy = width / record.scene.width, height / record.scene.height
    k = torch.tensor([k_box[0] * sx, k_box[1] * sy, k_box[2] * sx, k_box[3] * sy])
    top = detector.model.predict(sample.image[None], [k], top=1, flip_test=detector.config.eval.flip_test)[0]
    if not top:
        click.echo("  K-GPN: no grasp")
        return
    best, name = top[0], record.scene.object(subject).name
    truths = [g.scaled(sx, sy) for g in record.scene.grasps_of(subject)]
    verdict = "correct" if matches_any(best.grasp, truths) else "not matching a labelled grasp"
    g = best.grasp.scaled(1 / sx, 1 / sy)
    click.echo(f"  K-GPN grasp for the {name} (k = {how}): x {g.x:.0f} y {g.y:.0f} theta {g.theta:.0f} "
               f"w {g.w:.0f} h {g.h:.0f}, score {best.score:.2f}, {verdict}")
    draw_grasp(ImageDraw.Draw(canvas), g, PREDICTED)


def explain_scene(record: SceneRecord, out: Path, detector: LoadedModel | None,
                  grounder: LoadedModel | None = None) -> None:
    scene, lvmrd = record.scene, record.lvmrd
    canvas = render_scene(record.load_image(), scene, lvmrd)
    click.echo(f"scene {record.root.name}/{record.image_id}: {', '.join(o.name for o in scene.objects)}")
    spoken = lvmrd.grasp_descriptions()
    if not spoken:
        click.echo("  no collision-free object to describe")
        return
    said = spoken[0]
    click.echo(f"  robot says: '{said.text}'")
    target, k_box, how = said.subject, list(scene.object(said.subject).box), "its labelled box"
    human = [d for d in record.descriptions("human") if d.grasp]
    if human:
        typed = human[0]
        try:
            result = check_description(typed.text, scene, lvmrd.graph)
            free = "collision-free" if result.subject_collision_free else "not collision-free"
            click.echo(f"  a person types '{typed.text}': read as {result.parsed.subject} "
                       f"{RELATION_TEXT[result.parsed.relation]} {result.parsed.object}; "
                       f"{'true' if result.true else 'false'} here, subject {free}")
        except DescriptionError as err:
            click.echo(f"  a person types '{typed.text}': not understood ({err})")
        if grounder is not None:
            grounded = ground_correction(grounder, record, typed.text, typed.subject)
            if grounded is not None:
                target, k_box, how = typed.subject, grounded, "the grounded box"
    if detector is not None:
        grasp_on(detector, record, k_box, target, how, canvas)
    picture = out / f"{record.root.name}_{record.image_id}.png"
    canvas.save(picture)
    click.echo(f"  drawn: {picture}")


def run_demo(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for domain in ("sim", "real"):
        report = validate_root(SAMPLES / domain)
        status = "valid" if report.ok else f"INVALID ({len(report.problems)} problems)"
        click.echo(f"sample {domain}: {report.summary()} - {status}")
    detector = load_committed(DEFAULT_GRASP_WEIGHTS["oracle"])
    grounder = load_committed(DEFAULT_GROUNDING_WEIGHTS["bert"])
    if detector is None:
        click.echo("no trained grasp weights in weights/ yet: showing labels and language only")
    for record in SceneRecords(SAMPLES / "sim")[:3]:
        explain_scene(record, out, detector, grounder)
    click.echo(f"labels drawn in colour per object (grasps green = surface, red = covered); "
               f"the detector's grasp in magenta. Pictures in {out}/")
