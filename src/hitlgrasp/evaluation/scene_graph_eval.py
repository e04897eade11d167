"""Scores of the scene-graph baseline.

``predicate_recall@K`` (scene-graph detection, as Xu et al. score it): the share of an image's true
triples (subject, predicate, object) found among its K best predicted triples, a triple being found when
the predicate and both classes agree and both boxes overlap the true ones (IoU at least 0.5); averaged over
images. ``node_accuracy``: the node the RGCN ranks first overlaps a collision-free object.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor
from torchvision.ops import box_iou

from hitlgrasp.models.scene_graph.config import PREDICATES
from hitlgrasp.structures.scene import CLASSES


@dataclass
class ImageGraph:
    """One image's prediction: node boxes (pixels), classes and scores; ordered pairs with predicate
    probabilities; graspability scores; and the truth to score it against."""

    boxes: Tensor
    labels: Tensor
    scores: Tensor
    subjects: Tensor
    objects: Tensor
    predicate_probabilities: Tensor  # (P, len(PREDICATES))
    graspable: Tensor  # (N,)
    true_boxes: Tensor
    true_triples: list[tuple[int, str, int]]  # (row of true_boxes, predicate, row) for every related pair
    true_classes: list[str]
    collision_free_rows: set[int]


def top_triples(graph: ImageGraph, k: int) -> list[tuple[float, int, int, int]]:
    """The k best (score, subject node, predicate id, object node), predicates other than none."""
    if not len(graph.subjects):
        return []
    pair_scores = graph.scores[graph.subjects] * graph.scores[graph.objects]
    scores = pair_scores[:, None] * graph.predicate_probabilities[:, 1:]
    flat = scores.flatten()
    best = torch.argsort(flat, descending=True)[:k]
    width = len(PREDICATES) - 1
    return [(float(flat[i]), int(graph.subjects[i // width]), int(i % width) + 1, int(graph.objects[i // width]))
            for i in best.tolist()]


def triple_recall(graph: ImageGraph, k: int, iou: float) -> float | None:
    """The image's share of true triples found in its k best; None when it has none."""
    if not graph.true_triples:
        return None
    overlap = box_iou(graph.boxes.float(), graph.true_boxes) if len(graph.boxes) else None
    found = 0
    predicted = top_triples(graph, k)
    for s_true, predicate, o_true in graph.true_triples:
        p = PREDICATES.index(predicate)
        found += any(pid == p and CLASSES[int(graph.labels[s])] == graph.true_classes[s_true]
                     and CLASSES[int(graph.labels[o])] == graph.true_classes[o_true]
                     and overlap[s, s_true] >= iou and overlap[o, o_true] >= iou
                     for _, s, pid, o in predicted)
    return found / len(graph.true_triples)


def chosen_is_free(graph: ImageGraph, iou: float) -> bool:
    if not len(graph.boxes) or not graph.collision_free_rows:
        return False
    best = int(graph.graspable.argmax())
    overlap = box_iou(graph.boxes[best:best + 1].float(), graph.true_boxes)[0]
    return any(float(overlap[r]) >= iou for r in graph.collision_free_rows)


def scene_graph_metrics(graphs: list[ImageGraph], k: int = 20, iou: float = 0.5) -> dict[str, float]:
    if not graphs:
        raise ValueError("no image to score")
    recalls = [r for r in (triple_recall(g, k, iou) for g in graphs) if r is not None]
    return {f"predicate_recall@{k}": 100.0 * sum(recalls) / max(1, len(recalls)),
            "node_accuracy": 100.0 * sum(chosen_is_free(g, iou) for g in graphs) / len(graphs),
            "images": len(graphs)}
