"""Draw a labelled scene so that a person can check the labels by eye."""

from __future__ import annotations

from pathlib import Path

from PIL import Image, ImageDraw

from hitlgrasp.data.lvmrd import LvmrdAnnotation
from hitlgrasp.structures.grasp import Grasp
from hitlgrasp.structures.scene import Scene, rests_on_pairs

PALETTE = ((230, 25, 75), (60, 180, 75), (255, 225, 25), (0, 130, 200), (245, 130, 48),
           (145, 30, 180), (70, 240, 240), (240, 50, 230), (210, 245, 60), (0, 128, 128))
SURFACE_TRUE = (0, 200, 0)
SURFACE_FALSE = (220, 0, 0)


def draw_grasp(draw: ImageDraw.ImageDraw, grasp: Grasp, colour: tuple[int, int, int]) -> None:
    """Opening edges (p1-p2, p3-p0: where the jaws are) thick, the others thin."""
    p = [tuple(map(float, c)) for c in grasp.corners()]
    draw.line([p[0], p[1]], fill=colour, width=1)
    draw.line([p[2], p[3]], fill=colour, width=1)
    draw.line([p[1], p[2]], fill=colour, width=3)
    draw.line([p[3], p[0]], fill=colour, width=3)


def render_scene(image: Image.Image, scene: Scene, lvmrd: LvmrdAnnotation | None = None,
                 max_grasps_per_object: int = 4) -> Image.Image:
    """Boxes and classes in per-object colours, grasps green (surface) or red (covered), "on" arrows."""
    canvas = image.convert("RGB").copy()
    draw = ImageDraw.Draw(canvas)
    covered = lvmrd.graph.covered() if lvmrd else set()
    for n, obj in enumerate(scene.objects):
        colour = PALETTE[n % len(PALETTE)]
        draw.rectangle(obj.box, outline=colour, width=2)
        draw.text((obj.box[0] + 2, obj.box[1] + 1), f"{obj.index}:{obj.name}", fill=colour)
        for grasp in scene.grasps_of(obj.index)[:max_grasps_per_object]:
            draw_grasp(draw, grasp, SURFACE_FALSE if obj.index in covered else SURFACE_TRUE)
    if lvmrd:
        for upper, lower in sorted(rests_on_pairs(scene.objects)):  # direct contacts as lines, dot on the lower
            a, b = scene.object(upper).centre, scene.object(lower).centre
            draw.line([a, b], fill=(255, 255, 255), width=1)
            draw.ellipse([b[0] - 3, b[1] - 3, b[0] + 3, b[1] + 3], fill=(255, 255, 255))
        lines = [f"{scene.object(u).name} on {scene.object(low).name}" for u, low in sorted(lvmrd.graph.on)]
        lines.append("free: " + ", ".join(scene.object(i).name for i in lvmrd.collision_free))
        draw.multiline_text((4, 4), "\n".join(lines), fill=(255, 255, 255), stroke_width=1, stroke_fill=(0, 0, 0))
    return canvas


def save_render(image_file: Path, scene: Scene, lvmrd: LvmrdAnnotation | None, out: Path) -> None:
    with Image.open(image_file) as image:
        render_scene(image, scene, lvmrd).save(out)
