"""Grounding accuracy: acc@0.5 with "not found" counted as wrong, and how often absent objects are rejected."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import torch
from tqdm import tqdm

from hitlgrasp.data.grounding_dataset import Query
from hitlgrasp.evaluation.metrics import box_iou

MAX_PRESENT_REJECTED = 5.0  # percent of true sentences the chosen threshold may reject, at most
# a threshold chosen on val keeps the val rejection rate this many standard errors below that limit, so
# that the promise holds on scenes it was not chosen on (one-sided 95%)
SAFETY_Z = 1.645


class Grounder(Protocol):
    def eval(self) -> Any: ...

    def image_features(self, images: torch.Tensor) -> dict: ...

    def ground_features(self, features: dict, image_index: torch.Tensor, texts: list[str],
                        threshold: float = 0.5, regions: list[Any] | None = None) -> Sequence[Any]: ...


@dataclass(frozen=True)
class Outcome:
    present: bool  # the sentence names an object in the scene
    score: float  # 1 - p(not in the scene)
    box_correct: bool  # the box has IoU >= the threshold with the subject's box (False when absent)
    style: str = ""  # the sentence's phrasing (robot, human); the 5% rule holds for each one separately
    image: int | None = None  # which image it was asked about (its sentences' errors go together); None: its own


Item = tuple[torch.Tensor, dict[int, torch.Tensor], list[Query], Any]


def ground_outcomes(model: Grounder, items: Iterable[Item], batch_size: int = 32, iou: float = 0.5,
                    progress: bool = False, total: int | None = None) -> list[Outcome]:
    """Each image's features once, then its sentences in batches. An item is (image, the objects' boxes,
    the queries, the image's region table or None: see ``GroundingModel.ground_features``)."""
    model.eval()
    outcomes: list[Outcome] = []
    shown = tqdm(items, total=total, desc="eval grounding", disable=None if progress else True, leave=False)
    for image_index, (image, boxes, queries, table) in enumerate(shown):
        if not queries:
            continue
        with torch.no_grad():
            features = model.image_features(image[None])
        for start in range(0, len(queries), batch_size):
            chunk = queries[start:start + batch_size]
            index = torch.zeros(len(chunk), dtype=torch.long)
            results = model.ground_features(features, index, [q.text for q in chunk], 0.0,
                                            None if table is None else [table])
            for query, result in zip(chunk, results):
                present = query.subject is not None
                correct = present and box_iou(result.box, boxes[query.subject].tolist()) >= iou
                outcomes.append(Outcome(present, result.score, correct, query.style, image_index))
    return outcomes


def grounding_metrics(outcomes: list[Outcome], threshold: float) -> dict[str, float]:
    """Percentages: ``acc@0.5`` over sentences with a subject (a rejected one counts as wrong),
    ``rejected_absent`` over sentences without, ``rejected_present`` over sentences with; and counts."""
    present = [o for o in outcomes if o.present]
    absent = [o for o in outcomes if not o.present]

    def share(items: list[Outcome], test) -> float:
        return 100.0 * sum(map(test, items)) / len(items) if items else float("nan")

    return {
        "acc@0.5": share(present, lambda o: o.box_correct and o.score >= threshold),
        "rejected_absent": share(absent, lambda o: o.score < threshold),
        "rejected_present": share(present, lambda o: o.score < threshold),
        "n": float(len(outcomes)),
        "n_present": float(len(present)),
        "n_absent": float(len(absent)),
    }


@dataclass(frozen=True)
class Phrasing:
    """The true sentences of one phrasing: their scores and which image each was asked about (0..M-1)."""

    scores: torch.Tensor  # (N,) float64
    images: torch.Tensor  # (N,) long


def present_scores_by_style(outcomes: list[Outcome]) -> list[Phrasing]:
    """The true sentences of each phrasing, one :class:`Phrasing` per phrasing."""
    groups: dict[str, list[Outcome]] = {}
    for o in outcomes:
        if o.present:
            groups.setdefault(o.style, []).append(o)
    phrasings = []
    for items in groups.values():
        keys = [("own", n) if o.image is None else ("image", o.image) for n, o in enumerate(items)]
        index = {key: i for i, key in enumerate(dict.fromkeys(keys))}
        phrasings.append(Phrasing(torch.tensor([o.score for o in items], dtype=torch.float64),
                                  torch.tensor([index[key] for key in keys], dtype=torch.long)))
    return phrasings


def rejection_bound(phrasing: Phrasing, threshold: float, z: float) -> float:
    """Percent of the phrasing's true sentences the threshold rejects, plus ``z`` standard errors of that
    rate. The standard error is clustered by image (Liang and Zeger's sandwich estimate): one image's
    sentences tend to be rejected together, so they count as one draw, not as many."""
    rejected = (phrasing.scores < threshold).double()
    count = len(rejected)
    rate = float(rejected.mean())
    if z == 0 or rate == 0:
        return 100.0 * rate
    clusters = int(phrasing.images.max()) + 1
    per_image = torch.zeros(clusters, dtype=torch.float64).index_add_(0, phrasing.images, rejected)
    sizes = torch.bincount(phrasing.images, minlength=clusters).double()
    spread = float(((per_image - rate * sizes) ** 2).sum()) / count**2
    correction = clusters / (clusters - 1) if clusters > 1 else 1.0
    return 100.0 * (rate + z * math.sqrt(correction * spread))


def rejects_too_many(groups: list[Phrasing], threshold: float, z: float = 0.0) -> bool:
    """Whether, for any one phrasing (``groups``: :func:`present_scores_by_style`), the threshold's
    :func:`rejection_bound` exceeds MAX_PRESENT_REJECTED: a person reads only their own phrasing's false
    rejections, not the average. ``z`` 0: the measured rate itself."""
    return any(rejection_bound(group, threshold, z) > MAX_PRESENT_REJECTED for group in groups)


def choose_threshold(outcomes: list[Outcome], z: float = SAFETY_Z) -> float:
    """The threshold (0.01 steps) that maximises acc@0.5 plus the share of absent sentences rejected,
    among those whose rate of rejected true sentences, plus ``z`` standard errors, is at most
    MAX_PRESENT_REJECTED for each phrasing (:func:`rejects_too_many`); ties go low."""
    best, best_value = 0.0, float("-inf")
    groups = present_scores_by_style(outcomes)
    for step in range(0, 100):
        threshold = step / 100
        if rejects_too_many(groups, threshold, z):
            continue
        m = grounding_metrics(outcomes, threshold)
        value = m["acc@0.5"] + (m["rejected_absent"] if m["n_absent"] else 0.0)
        if value > best_value:
            best, best_value = threshold, value
    return best
