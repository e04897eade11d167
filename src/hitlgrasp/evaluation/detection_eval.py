"""Detection accuracy: mean over classes of the average precision at one IoU (PASCAL VOC, every point)."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable

import numpy as np
import torch
from torchvision.ops import box_iou


def average_precision(recall: np.ndarray, precision: np.ndarray) -> float:
    """Area under the precision-recall curve with precision made monotone (VOC 2010 and later)."""
    r = np.concatenate([[0.0], recall, [1.0]])
    p = np.concatenate([[0.0], precision, [0.0]])
    p = np.maximum.accumulate(p[::-1])[::-1]
    steps = np.nonzero(r[1:] != r[:-1])[0]
    return float(np.sum((r[steps + 1] - r[steps]) * p[steps + 1]))


def mean_average_precision(images: Iterable[tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor,
                                                  torch.Tensor]], iou: float = 0.5) -> dict[str, float]:
    """``images``: per image (detected boxes, their classes, their scores, true boxes, true classes).
    A detection is right when it is the best-scoring match (IoU >= ``iou``) of a true box of its class not
    matched yet. Returns ``mAP`` (percent, over the classes that occur) and each class's AP."""
    scored: dict[int, list[tuple[float, bool]]] = defaultdict(list)
    positives: dict[int, int] = defaultdict(int)
    for boxes, labels, scores, true_boxes, true_labels in images:
        for c in true_labels.tolist():
            positives[c] += 1
        for c in set(labels.tolist()):
            mine = (labels == c).nonzero().squeeze(1)
            mine = mine[scores[mine].argsort(descending=True)]
            truth = (true_labels == c).nonzero().squeeze(1)
            overlaps = box_iou(boxes[mine], true_boxes[truth]) if len(truth) else torch.zeros(len(mine), 0)
            taken = torch.zeros(len(truth), dtype=torch.bool)
            for row, det in enumerate(mine.tolist()):
                hit = False
                if len(truth):
                    candidates = overlaps[row].clone()
                    candidates[taken] = -1
                    best = int(candidates.argmax())
                    if candidates[best] >= iou:
                        taken[best], hit = True, True
                scored[c].append((float(scores[det]), hit))
    per_class = {}
    for c, count in positives.items():
        ranked = sorted(scored.get(c, []), key=lambda item: -item[0])
        hits = np.array([h for _, h in ranked], dtype=float)
        tp, fp = np.cumsum(hits), np.cumsum(1 - hits)
        recall = tp / count if len(hits) else np.zeros(0)
        precision = tp / np.maximum(tp + fp, 1e-9) if len(hits) else np.zeros(0)
        per_class[c] = average_precision(recall, precision)
    mean = 100.0 * float(np.mean(list(per_class.values()))) if per_class else float("nan")
    return {"mAP": mean, **{f"AP/{c}": 100.0 * v for c, v in per_class.items()}}
