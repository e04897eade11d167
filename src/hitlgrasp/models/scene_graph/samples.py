"""The scene graph's view of a split: each image's confident regions as nodes, with what they truly are.

A node is matched to the ground-truth object its box overlaps most (IoU at least 0.5). Its graspability
label says whether that object is collision-free; a pair's predicate label is the relation of the two
objects in the scene graph (none when either node matches nothing, or both match the same object).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import torch
from torch import Tensor
from torchvision.ops import box_iou

from hitlgrasp.data.records import SceneRecord
from hitlgrasp.models.region_detector.cache import split_regions
from hitlgrasp.models.region_detector.inputs import region_inputs
from hitlgrasp.models.region_detector.model import RegionDetector, Regions
from hitlgrasp.models.scene_graph.config import PREDICATES, SceneGraphConfig


@dataclass
class GraphSample:
    record: SceneRecord
    inputs: Tensor  # (N, input_dim)
    boxes: Tensor  # (N, 4) fractions of the image
    pixel_boxes: Tensor  # (N, 4) in the detector's input pixels
    labels: Tensor  # (N,) detected class ids
    scores: Tensor  # (N,) detection scores
    matched: Tensor  # (N,) VMRD index of the matched object, 0 for none
    true_boxes: Tensor  # (M, 4) every object's box, in the detector's input pixels
    true_indices: list[int]  # the VMRD index of each true box

    @property
    def graspable(self) -> Tensor:
        free = set(self.record.lvmrd.collision_free)
        return torch.tensor([float(int(i) in free) for i in self.matched])

    def predicates(self, subjects: Tensor, objects: Tensor) -> Tensor:
        """(P,) predicate ids of the ordered node pairs."""
        graph = self.record.lvmrd.graph
        out = []
        for s, o in zip(self.matched[subjects].tolist(), self.matched[objects].tolist()):
            label = 0
            if s and o and s != o:
                label = next((k for k, p in enumerate(PREDICATES) if k and graph.holds(s, p, o)), 0)
            out.append(label)
        return torch.tensor(out, dtype=torch.long)


class NodeSelection(Protocol):
    """What chooses the regions a model reads (the scene graph's nodes, and the occlusion reader's regions)."""

    min_score: float
    max_nodes: int


def nodes(regions: Regions, config: NodeSelection) -> Tensor:
    """Indices of the regions that become nodes: scored at least ``min_score``, best first, at most
    ``max_nodes``, and the best region even when none reaches the score."""
    order = torch.argsort(regions.scores, descending=True)
    keep = order[regions.scores[order] >= config.min_score][: config.max_nodes]
    return keep if len(keep) or not len(order) else order[:1]


def graph_sample(record: SceneRecord, regions: Regions, width: int, height: int, config: SceneGraphConfig,
                 ) -> GraphSample:
    """``regions`` in the pixels of a ``width`` x ``height`` view of the record's image."""
    keep = nodes(regions, config)
    kept = Regions(regions.boxes[keep], regions.labels[keep], regions.scores[keep], regions.features[keep])
    true_boxes = object_boxes(record, width, height)
    indices = [o.index for o in record.scene.objects]
    matched = matched_objects(kept.boxes.float(), record, width, height)
    scale = torch.tensor([width, height, width, height], dtype=torch.float32)
    return GraphSample(record, region_inputs(kept, width, height, True), kept.boxes.float() / scale,
                       kept.boxes.float(), kept.labels, kept.scores.float(), matched, true_boxes, indices)


def matched_objects(boxes: Tensor, record: SceneRecord, width: int, height: int) -> Tensor:
    """(N,) the VMRD index of the true object each box (N, 4; pixels of a ``width`` x ``height`` view) overlaps
    most, if by IoU 0.5; 0 for none."""
    true_boxes = object_boxes(record, width, height)
    matched = torch.zeros(len(boxes), dtype=torch.long)
    if len(boxes) and len(true_boxes):
        iou, best = box_iou(boxes, true_boxes).max(1)
        indices = torch.tensor([o.index for o in record.scene.objects])
        matched = torch.where(iou >= 0.5, indices[best], matched)
    return matched


def object_boxes(record: SceneRecord, width: int, height: int) -> Tensor:
    """(M, 4) every object's box scaled to a ``width`` x ``height`` view of the image."""
    sx, sy = width / record.scene.width, height / record.scene.height
    boxes = [[o.box[0] * sx, o.box[1] * sy, o.box[2] * sx, o.box[3] * sy] for o in record.scene.objects]
    return torch.tensor(boxes, dtype=torch.float32).reshape(-1, 4)


def graph_samples(root: Path, split: str, detector: RegionDetector, detector_sha: str, config: SceneGraphConfig,
                  limit: int | None = None, progress: bool = True) -> list[GraphSample]:
    c = detector.config
    return [graph_sample(record, regions, c.width, c.height, config)
            for record, regions in split_regions(root, split, detector, detector_sha, limit, progress)]

