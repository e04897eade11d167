"""R@n / P@n of the grasp detector in oracle (ground-truth k) or end2end (no k) mode."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import torch
from tqdm import tqdm

from hitlgrasp.data.grasp_dataset import GraspSample
from hitlgrasp.evaluation.metrics import recall_precision
from hitlgrasp.structures.grasp import Grasp
from hitlgrasp.structures.scene import CLASSES

MODES = ("oracle", "end2end")


class RankedGrasp(Protocol):
    grasp: Grasp


class GraspPredictor(Protocol):
    """What scoring needs of a grasp detector (K-GPN or End2End): ranked grasps per image."""

    def eval(self) -> Any: ...

    def predict(self, images: torch.Tensor, k_boxes: list[torch.Tensor | None] | None = None, top: int | None = None,
                flip_test: bool = False,
                k_classes: list[int | None] | None = None) -> Sequence[Sequence[RankedGrasp]]: ...


@dataclass
class GraspQuery:
    """What one image asks of the detector and what counts as correct."""

    k: torch.Tensor | None
    truths: list[Grasp]
    k_class: int | None = None  # the index in CLASSES of the object k holds (oracle: its labelled class)


def oracle_target(sample: GraspSample) -> int | None:
    """Position (in sample.object_*) of the lowest-index collision-free object that has grasps."""
    free = sample.free_positions_with_grasps()
    return min(free, key=lambda p: int(sample.object_index[p])) if free else None


def make_query(sample: GraspSample, mode: str, any_free: bool = False) -> GraspQuery | None:
    """The same target object in both modes (the paper scores every row against "the collision-free
    object"): ``oracle`` gives its box as k, ``end2end`` gives no k. ``any_free`` is a lenient variant
    for end2end that accepts a grasp on any collision-free object."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    objects = sample.targets["object"].tolist()
    if any_free:
        if mode != "end2end":
            raise ValueError("any_free applies to end2end only: oracle must hit the object it is given")
        free = {int(sample.object_index[p]) for p in sample.free_positions_with_grasps()}
        truths = [g for g, o in zip(sample.grasps, objects) if o in free]
        return GraspQuery(None, truths) if truths else None
    pos = oracle_target(sample)
    if pos is None:
        return None
    index = int(sample.object_index[pos])
    k = sample.object_boxes[pos] if mode == "oracle" else None
    k_class = CLASSES.index(sample.class_name(pos)) if mode == "oracle" else None
    return GraspQuery(k, [g for g, o in zip(sample.grasps, objects) if o == index], k_class)


def evaluate_grasps(model: GraspPredictor, samples: Iterable[GraspSample], mode: str, batch_size: int = 8,
                    progress: bool = False, total: int | None = None, any_free: bool = False,
                    flip_test: bool = False, name_k: bool = True) -> dict[str, float]:
    """Percentages R@1..10 and P@1..10, plus ``images`` scored and ``skipped`` (no valid target). Oracle mode
    tells a model with the class input k's labelled class, unless ``name_k`` is False."""
    model.eval()
    predictions, truths, skipped, batch = [], [], 0, []

    def flush() -> None:
        images = torch.stack([s.image for s, _ in batch])
        ks = [q.k for _, q in batch] if mode == "oracle" else None
        classes = [q.k_class for _, q in batch] if mode == "oracle" and name_k else None
        for ranked, (_, query) in zip(model.predict(images, ks, top=10, flip_test=flip_test, k_classes=classes),
                                      batch):
            predictions.append([p.grasp for p in ranked])
            truths.append(query.truths)
        batch.clear()

    disable = None if progress else True  # None: a bar on a terminal, none in a log file
    for sample in tqdm(samples, total=total, desc=f"eval {mode}", disable=disable, leave=False):
        query = make_query(sample, mode, any_free)
        if query is None:
            skipped += 1
            continue
        batch.append((sample, query))
        if len(batch) == batch_size:
            flush()
    if batch:
        flush()
    if not predictions:
        raise ValueError("no image in this split has a collision-free object with grasps")
    return {**recall_precision(predictions, truths), "images": float(len(predictions)), "skipped": float(skipped)}


K_BOX_MARGIN = 4.0  # pixels a grasp centre may lie outside k's box and still count as on it


def centre_in_box(grasp: Grasp, box: list[float], margin: float = K_BOX_MARGIN) -> bool:
    """Whether the grasp's centre lies in ``box``, give or take ``margin`` pixels."""
    return box[0] - margin <= grasp.x <= box[2] + margin and box[1] - margin <= grasp.y <= box[3] + margin


def k_following(model: GraspPredictor, samples: Iterable[GraspSample], top: int = 3,
                flip_test: bool = False) -> tuple[int, int]:
    """(followed, tried): for scenes with two or more collision-free objects, each of the first two is
    given as k in turn, and a query is followed when all ``top`` grasps lie in its box. Shows that
    K-GPN obeys the grounded object rather than picking its own favourite."""
    model.eval()
    followed = tried = 0
    for sample in samples:
        free = [p for p in range(len(sample.object_index)) if sample.collision_free[p]]
        if len(free) < 2:
            continue
        for pos in free[:2]:
            box = sample.object_boxes[pos].tolist()
            ranked = model.predict(sample.image[None], [sample.object_boxes[pos]], top=top, flip_test=flip_test)[0]
            tried += 1
            followed += bool(ranked) and all(centre_in_box(p.grasp, box) for p in ranked)
    return followed, tried
