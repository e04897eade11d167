"""``hitlgrasp data generate``: many scenes in parallel, resumable, byte-identical for a seed."""

from __future__ import annotations

import json
import multiprocessing
import random
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image
from tqdm import tqdm

from hitlgrasp.data.lvmrd import build_lvmrd, lvmrd_path, write_lvmrd
from hitlgrasp.data.splits import make_splits, write_splits
from hitlgrasp.data.synth import physics
from hitlgrasp.data.synth.annotate import annotate
from hitlgrasp.data.synth.domains import DOMAINS
from hitlgrasp.data.synth.scene_builder import simulate_scene
from hitlgrasp.data.vmrd import DEPTH, IMAGES, META, SEGMENTATION, write_scene
from hitlgrasp.files import atomic_write, atomic_write_text

JPEG_QUALITY = 92
DEFAULT_SIZE = (320, 240)
MIN_OBJECTS, MAX_ATTEMPTS = 2, 10


@dataclass(frozen=True)
class GenerateOptions:
    out: Path
    scenes: int
    seed: int
    domain: str = "sim"
    width: int = DEFAULT_SIZE[0]
    height: int = DEFAULT_SIZE[1]
    first_index: int = 1

    def image_id(self, n: int) -> str:
        return f"{self.first_index + n:05d}"


def scene_done(out: Path, image_id: str) -> bool:
    """The L-VMRD file is written last, so its presence means the scene is complete."""
    return lvmrd_path(out, image_id).exists()


_worker: dict = {}


def _init_worker() -> None:
    _worker["client"] = physics.connect()
    _worker["scratch"] = Path(tempfile.mkdtemp(prefix="hitlgrasp-"))


def generate_one(options: GenerateOptions, n: int) -> tuple[str, int]:
    """Simulate, render, label and write scene ``n``; returns (id, objects)."""
    if "client" not in _worker:
        _init_worker()
    image_id = options.image_id(n)
    rng = random.Random(f"hitlgrasp-{options.seed}-{options.domain}-{n}")
    for _ in range(MAX_ATTEMPTS):  # objects can roll out of view; redraw until two are visible
        sim = simulate_scene(_worker["client"], rng, DOMAINS[options.domain], options.width, options.height,
                             _worker["scratch"])
        scene, index_seg, meta = annotate(sim, image_id)
        if len(scene.objects) >= MIN_OBJECTS:
            break
    meta["domain"], meta["seed"] = options.domain, options.seed
    out = options.out
    atomic_write(out / IMAGES / f"{image_id}.jpg",
                  lambda p: Image.fromarray(sim.rgb).save(p, "JPEG", quality=JPEG_QUALITY))
    depth_mm = np.clip(np.round(sim.depth * 1000), 0, 65535).astype(np.uint16)
    atomic_write(out / DEPTH / f"{image_id}.png", lambda p: Image.fromarray(depth_mm).save(p, "PNG"))
    atomic_write(out / SEGMENTATION / f"{image_id}.png", lambda p: Image.fromarray(index_seg).save(p, "PNG"))
    atomic_write_text(out / META / f"{image_id}.json", json.dumps(meta, indent=1))
    write_scene(out, scene)
    write_lvmrd(build_lvmrd(scene, options.seed), out)
    return image_id, len(scene.objects)


def _run(args: tuple[GenerateOptions, int]) -> tuple[str, int]:
    return generate_one(*args)


def _held_options(meta_file: Path) -> tuple:
    """(domain, width, height, seed) that one scene's Meta file records; ValueError when it is unreadable."""
    try:
        meta = json.loads(meta_file.read_text())
        size = meta["camera"]["intrinsics"]
        return meta.get("domain"), int(size["width"]), int(size["height"]), meta.get("seed")
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise ValueError(f"{meta_file}: unreadable Meta file ({type(err).__name__}); this root cannot be "
                         f"resumed safely, use another --out") from None


def check_resumable(options: GenerateOptions) -> None:
    """Writing into an existing folder is allowed only to resume a set this command generated with the same
    domain, size and seed (every scene's Meta file is checked, and every annotation must have one), and only
    when no scene already there would fall out of the split files."""
    out = options.out
    if not out.exists():
        return
    if not out.is_dir():
        raise ValueError(f"{out} exists and is not a folder")
    if not any(out.iterdir()):
        return
    annotations = {p.stem for p in (out / "Annotations").glob("*.xml")}
    metas = sorted((out / META).glob("*.json"))
    if not metas or annotations - {p.stem for p in metas}:
        raise ValueError(f"{out} holds files that this command did not generate (a scene without its Meta file); "
                         f"use another --out")
    wanted = (options.domain, options.width, options.height, options.seed)
    for meta_file in metas:
        held = _held_options(meta_file)
        if held != wanted:
            raise ValueError(f"{out} already holds {held[0]} scenes of {held[1]}x{held[2]} from seed {held[3]}; "
                             f"use another --out for {wanted[0]} scenes of {wanted[1]}x{wanted[2]} from seed "
                             f"{wanted[3]}")
    requested = {options.image_id(n) for n in range(options.scenes)}
    extra = sorted(p.stem for p in metas if p.stem not in requested)
    if extra:
        raise ValueError(f"{out} already holds {len(metas)} scenes, {len(extra)} of them beyond --scenes "
                         f"{options.scenes} (from {extra[0]}); the split files would drop them: pass --scenes "
                         f"{len(requested) + len(extra)} or more, or use another --out")


def generate(options: GenerateOptions, workers: int = 1, progress: bool = True) -> list[str]:
    """Write every missing scene, then the split files over all scenes; returns all ids."""
    if options.domain not in DOMAINS:
        raise ValueError(f"unknown domain {options.domain!r}; choose from {', '.join(DOMAINS)}")
    check_resumable(options)
    try:
        options.out.mkdir(parents=True, exist_ok=True)
        probe = options.out / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as err:
        raise ValueError(f"{options.out}: cannot write there ({err.strerror})") from None
    todo = [n for n in range(options.scenes) if not scene_done(options.out, options.image_id(n))]
    bar = tqdm(total=options.scenes, initial=options.scenes - len(todo), desc=f"generate {options.domain}",
               unit="scene", disable=not progress)
    if workers <= 1:
        for n in todo:
            generate_one(options, n)
            bar.update()
    else:
        context = multiprocessing.get_context("spawn")
        with context.Pool(workers, initializer=_init_worker) as pool:
            for _ in pool.imap_unordered(_run, [(options, n) for n in todo]):
                bar.update()
    bar.close()
    ids = [options.image_id(n) for n in range(options.scenes)]
    write_splits(options.out, make_splits(ids, options.seed))
    return ids
