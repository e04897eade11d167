"""The scene-graph baseline's choice for one image: the most graspable node's box."""

from __future__ import annotations

import torch

from hitlgrasp.models.region_detector.inputs import region_inputs
from hitlgrasp.models.region_detector.model import Regions
from hitlgrasp.models.scene_graph.model import SceneGraphModel
from hitlgrasp.models.scene_graph.samples import nodes


@torch.no_grad()
def most_graspable(model: SceneGraphModel, regions: Regions, width: int, height: int
                   ) -> tuple[list[float], float] | None:
    """(box in the regions' pixels, graspability probability) of the best node of a ``width`` x ``height``
    image's regions; None when there is no region."""
    keep = nodes(regions, model.config)
    if not len(keep):
        return None
    kept = Regions(regions.boxes[keep].float(), regions.labels[keep], regions.scores[keep], regions.features[keep])
    scale = torch.tensor([width, height, width, height], dtype=torch.float32)
    out = model(region_inputs(kept, width, height, True), kept.boxes / scale)
    best = int(out.graspable_logits.argmax())
    return kept.boxes[best].tolist(), float(torch.sigmoid(out.graspable_logits[best]))
