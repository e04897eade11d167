"""The scene graph's reading of one image: each node's box, graspability (the baseline picks the most
graspable), how likely something lies on it and each pair's predicates, and those figures for the object (or
pair) at given boxes (the asking robot's check of its own plan, the robot's check of its explanation)."""

from __future__ import annotations

from typing import NamedTuple

import torch
import torch.nn.functional as F
from torchvision.ops import box_iou

from hitlgrasp.models.few_threads import few_threads
from hitlgrasp.models.region_detector.inputs import region_inputs
from hitlgrasp.models.region_detector.model import Regions
from hitlgrasp.models.scene_graph.config import PREDICATES
from hitlgrasp.models.scene_graph.model import GraphOutput, SceneGraphModel
from hitlgrasp.models.scene_graph.samples import nodes

ON, UNDER = PREDICATES.index("on"), PREDICATES.index("under")


class GraphNodes(NamedTuple):
    """One image's scene-graph nodes: boxes (N, 4), graspability (N,), ``covered`` (N,), the graph's
    likeliest edge saying another node lies on this one, and ``predicates`` (N, N, len(PREDICATES)), each
    ordered pair's (subject, object) predicate probabilities (0 on the diagonal)."""

    boxes: torch.Tensor
    graspable: torch.Tensor
    covered: torch.Tensor
    predicates: torch.Tensor


def covered_probability(out: GraphOutput, count: int) -> torch.Tensor:
    """(count,) for each node the highest probability the graph gives an edge "another node on it" (the edge
    (other, node) named "on", or (node, other) named "under"); 0 for a lone node."""
    p = F.softmax(out.predicate_logits, 1)
    covered = torch.zeros(count)
    covered = covered.scatter_reduce(0, out.objects, p[:, ON], "amax")
    return covered.scatter_reduce(0, out.subjects, p[:, UNDER], "amax")


@torch.no_grad()
def graspable_nodes(model: SceneGraphModel, regions: Regions, width: int, height: int) -> GraphNodes:
    """The scene graph's nodes of a ``width`` x ``height`` image's regions, boxes in the regions' pixels."""
    keep = nodes(regions, model.config)
    if not len(keep):
        return GraphNodes(torch.zeros(0, 4), torch.zeros(0), torch.zeros(0), torch.zeros(0, 0, len(PREDICATES)))
    kept = Regions(regions.boxes[keep].float(), regions.labels[keep], regions.scores[keep], regions.features[keep])
    scale = torch.tensor([width, height, width, height], dtype=torch.float32)
    with few_threads():  # a graph of some twenty nodes: small operations, faster on one thread
        out = model(region_inputs(kept, width, height, True), kept.boxes / scale)
    predicates = torch.zeros(len(keep), len(keep), len(PREDICATES))
    predicates[out.subjects, out.objects] = F.softmax(out.predicate_logits, 1)
    return GraphNodes(kept.boxes, torch.sigmoid(out.graspable_logits), covered_probability(out, len(keep)),
                      predicates)


def node_figure_at(boxes: torch.Tensor, figures: torch.Tensor, box: list[float], min_iou: float = 0.5) -> float:
    """A per-node figure (graspability, or ``covered``) of the node that best overlaps ``box`` (same pixels); 0
    when none overlaps it by ``min_iou``: the scene graph does not see the object there, so it cannot vouch for
    it."""
    if not len(boxes):
        return 0.0
    overlap = box_iou(torch.tensor([box], dtype=torch.float32), boxes.float())[0]
    best = int(overlap.argmax())
    return float(figures[best]) if float(overlap[best]) >= min_iou else 0.0


def relation_probability(graph: GraphNodes, subject_box: list[float], object_box: list[float], relation: str,
                         min_iou: float = 0.5) -> float:
    """The probability the graph gives ``relation`` (a predicate) from the node at ``subject_box`` to the node at
    ``object_box`` (the nodes that overlap them most, by ``min_iou``, and not one node); 0 when the graph does not
    see the pair."""
    if len(graph.boxes) < 2:
        return 0.0
    overlap = box_iou(torch.tensor([subject_box, object_box], dtype=torch.float32), graph.boxes.float())
    best, nodes_at = overlap.max(1)
    subject, obj = nodes_at.tolist()
    if float(best.min()) < min_iou or subject == obj:
        return 0.0
    return float(graph.predicates[subject, obj, PREDICATES.index(relation)])
