"""R@n, P@n (docs/facts.md, paper Appendix "Metric Details") and grounding accuracy at IoU 0.5.

``n`` is a rank cut-off (the paper writes R@k); ``k`` in this package always means the grounded box.
"""

from __future__ import annotations

from collections.abc import Sequence

from hitlgrasp.structures.grasp import Grasp, matches_any

CUTOFFS = (1, 3, 5, 10)


def correctness(ranked: Sequence[Grasp], truths: Sequence[Grasp], n: int) -> list[bool]:
    """For each of the top-n predictions: does it match some ground-truth grasp?"""
    return [matches_any(g, list(truths)) for g in list(ranked)[:n]]


def recall_precision(predictions: Sequence[Sequence[Grasp]], truths: Sequence[Sequence[Grasp]],
                     cutoffs: Sequence[int] = CUTOFFS) -> dict[str, float]:
    """Percentages keyed ``R@n`` and ``P@n``.

    R@n: share of images where at least one of the top-n grasps is correct.
    P@n: correct grasps among the top n, divided by n (a missing prediction counts as wrong),
    averaged over images.
    """
    if len(predictions) != len(truths):
        raise ValueError("one prediction list per image is needed")
    if not predictions:
        raise ValueError("no images to score")
    top = max(cutoffs)
    hits = [correctness(p, t, top) for p, t in zip(predictions, truths)]
    result: dict[str, float] = {}
    for n in cutoffs:
        result[f"R@{n}"] = 100.0 * sum(any(h[:n]) for h in hits) / len(hits)
    for n in cutoffs:
        result[f"P@{n}"] = 100.0 * sum(sum(h[:n]) / n for h in hits) / len(hits)
    return result


def box_iou(a: Sequence[float], b: Sequence[float]) -> float:
    """Intersection over union of two (x1, y1, x2, y2) boxes."""
    iw = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    ih = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = iw * ih
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


def grounding_accuracy(predicted: Sequence[Sequence[float]], target: Sequence[Sequence[float]],
                       threshold: float = 0.5) -> float:
    """Percentage of predicted boxes whose IoU with the target box is at least ``threshold``."""
    if len(predicted) != len(target) or not predicted:
        raise ValueError("need one predicted box per target box, and at least one")
    correct = sum(box_iou(p, t) >= threshold for p, t in zip(predicted, target))
    return 100.0 * correct / len(predicted)
