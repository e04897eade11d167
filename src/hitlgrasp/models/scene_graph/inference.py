"""The scene graph's reading of one image: each node's box and graspability (the baseline picks the most
graspable), and how graspable it finds the object at a given box (the asking robot's check of its own plan)."""

from __future__ import annotations

import torch
from torchvision.ops import box_iou

from hitlgrasp.models.few_threads import few_threads
from hitlgrasp.models.region_detector.inputs import region_inputs
from hitlgrasp.models.region_detector.model import Regions
from hitlgrasp.models.scene_graph.model import SceneGraphModel
from hitlgrasp.models.scene_graph.samples import nodes


@torch.no_grad()
def graspable_nodes(model: SceneGraphModel, regions: Regions, width: int, height: int
                    ) -> tuple[torch.Tensor, torch.Tensor]:
    """The scene graph's nodes of a ``width`` x ``height`` image's regions: their boxes (N, 4) in the
    regions' pixels and their graspability probabilities (N,)."""
    keep = nodes(regions, model.config)
    if not len(keep):
        return torch.zeros(0, 4), torch.zeros(0)
    kept = Regions(regions.boxes[keep].float(), regions.labels[keep], regions.scores[keep], regions.features[keep])
    scale = torch.tensor([width, height, width, height], dtype=torch.float32)
    with few_threads():  # a graph of some twenty nodes: small operations, faster on one thread
        out = model(region_inputs(kept, width, height, True), kept.boxes / scale)
    return kept.boxes, torch.sigmoid(out.graspable_logits)


def graspability_of(boxes: torch.Tensor, probs: torch.Tensor, box: list[float], min_iou: float = 0.5) -> float:
    """The graspability of the node that best overlaps ``box`` (same pixels); 0 when none overlaps it by
    ``min_iou``: the scene graph does not see the object there, so it cannot vouch for it."""
    if not len(boxes):
        return 0.0
    overlap = box_iou(torch.tensor([box], dtype=torch.float32), boxes.float())[0]
    best = int(overlap.argmax())
    return float(probs[best]) if float(overlap[best]) >= min_iou else 0.0
