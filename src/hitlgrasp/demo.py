"""``hitlgrasp demo``: the most complete thing that works on the bundled sample scenes."""

from __future__ import annotations

from pathlib import Path

import click
from PIL import ImageDraw

from hitlgrasp.data.draw import draw_grasp, render_scene
from hitlgrasp.data.grasp_dataset import grasp_sample
from hitlgrasp.data.records import SceneRecord, SceneRecords
from hitlgrasp.data.validate import validate_root
from hitlgrasp.language.checker import DescriptionError, check_description
from hitlgrasp.paths import DEFAULT_GRASP_WEIGHTS, SAMPLES
from hitlgrasp.registry import LoadedModel, load
from hitlgrasp.structures.grasp import matches_any

PREDICTED = (255, 0, 255)
RELATION_TEXT = {"on": "on", "under": "under", "left": "left of", "right": "right of"}


def load_default_kgpn() -> LoadedModel | None:
    """The committed K-GPN weights, or None when they have not been trained yet."""
    stem = DEFAULT_GRASP_WEIGHTS["oracle"]
    if not stem.with_suffix(".json").exists():
        return None
    return load(stem)


def explain_scene(record: SceneRecord, out: Path, detector: LoadedModel | None) -> None:
    scene, lvmrd = record.scene, record.lvmrd
    canvas = render_scene(record.load_image(), scene, lvmrd)
    click.echo(f"scene {record.root.name}/{record.image_id}: {', '.join(o.name for o in scene.objects)}")
    spoken = lvmrd.grasp_descriptions()
    if not spoken:
        click.echo("  no collision-free object to describe")
        return
    said = spoken[0]
    click.echo(f"  robot says: '{said.text}'")
    human = [d for d in record.descriptions("human") if d.grasp]
    if human:
        try:
            result = check_description(human[0].text, scene, lvmrd.graph)
            free = "collision-free" if result.subject_collision_free else "not collision-free"
            click.echo(f"  a person types '{human[0].text}': read as {result.parsed.subject} "
                       f"{RELATION_TEXT[result.parsed.relation]} {result.parsed.object}; "
                       f"{'true' if result.true else 'false'} here, subject {free}")
        except DescriptionError as err:
            click.echo(f"  a person types '{human[0].text}': not understood ({err})")
    if detector is not None:
        sample = grasp_sample(record, detector.config.model.width, detector.config.model.height)
        pos = [int(i) for i in sample.object_index].index(said.subject)
        top = detector.model.predict(sample.image[None], [sample.object_boxes[pos]], top=1,
                                     flip_test=detector.config.eval.flip_test)[0]
        if top:
            best = top[0]
            truths = scene.grasps_of(said.subject)
            verdict = "correct" if matches_any(best.grasp, truths) else "not matching a labelled grasp"
            g = best.grasp
            click.echo(f"  K-GPN grasp on the {scene.object(said.subject).name} (k = its labelled box): "
                       f"x {g.x:.0f} y {g.y:.0f} theta {g.theta:.0f} w {g.w:.0f} h {g.h:.0f}, "
                       f"score {best.score:.2f}, {verdict}")
            draw_grasp(ImageDraw.Draw(canvas), g, PREDICTED)
    picture = out / f"{record.root.name}_{record.image_id}.png"
    canvas.save(picture)
    click.echo(f"  drawn: {picture}")


def run_demo(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for domain in ("sim", "real"):
        report = validate_root(SAMPLES / domain)
        status = "valid" if report.ok else f"INVALID ({len(report.problems)} problems)"
        click.echo(f"sample {domain}: {report.summary()} - {status}")
    detector = load_default_kgpn()
    if detector is None:
        click.echo("no trained grasp weights in weights/ yet: showing labels and language only")
    for record in SceneRecords(SAMPLES / "sim")[:3]:
        explain_scene(record, out, detector)
    click.echo(f"labels drawn in colour per object (grasps green = surface, red = covered); "
               f"the detector's grasp in magenta. Pictures in {out}/")
