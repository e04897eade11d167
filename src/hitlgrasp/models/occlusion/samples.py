"""The occlusion reader's view of a split: each image's confident regions (the scene graph's nodes), the pairs of
them that touch, and which of each pair truly lies on the other.

A region is matched to the ground-truth object its box overlaps most (IoU at least 0.5); a pair's label comes from
the scene graph's "on" (closed transitively), "neither" when either region matches nothing or both match one
object. The reader trains on the true boxes, jittered (a detected region that matches nothing may still lie on
another object, and would teach it "neither" where the pixels say "on"), and is validated on detected regions.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import torch
from torch import Tensor

from hitlgrasp.data.records import SceneRecord
from hitlgrasp.models.occlusion.config import OUTCOMES, OcclusionConfig
from hitlgrasp.models.occlusion.model import touching_pairs
from hitlgrasp.models.region_detector.cache import split_regions
from hitlgrasp.models.region_detector.model import RegionDetector, Regions
from hitlgrasp.models.scene_graph.samples import matched_objects, nodes, object_boxes


@dataclass
class PairSample:
    record: SceneRecord
    boxes: Tensor  # (N, 4) the read regions, in the detector's input pixels
    matched: Tensor  # (N,) VMRD index of the matched object, 0 for none
    pairs: Tensor  # (P, 2) touching regions, first < second
    labels: Tensor  # (P,) index into OUTCOMES
    width: int
    height: int

    @property
    def covered(self) -> Tensor:
        """(N,) whether the matched object has something on it (False for a region that matches nothing)."""
        free = set(self.record.lvmrd.collision_free)
        return torch.tensor([bool(int(i)) and int(i) not in free for i in self.matched])


def pair_labels(record: SceneRecord, matched: Tensor, pairs: Tensor) -> Tensor:
    on = record.lvmrd.graph.on
    labels = []
    for a, b in matched[pairs].tolist() if len(pairs) else []:
        label = 0
        if a and b and a != b:
            label = OUTCOMES.index("first on second") if (a, b) in on else (
                OUTCOMES.index("second on first") if (b, a) in on else 0)
        labels.append(label)
    return torch.tensor(labels, dtype=torch.long)


def pair_sample(record: SceneRecord, regions: Regions, width: int, height: int, config: OcclusionConfig
                ) -> PairSample:
    """``regions`` in the pixels of a ``width`` x ``height`` view of the record's image (what the reader reads at
    test time)."""
    boxes = regions.boxes[nodes(regions, config)].float()
    matched = matched_objects(boxes, record, width, height)
    pairs = touching_pairs(boxes, config.touch)
    return PairSample(record, boxes, matched, pairs, pair_labels(record, matched, pairs), width, height)


def truth_sample(record: SceneRecord, width: int, height: int, config: OcclusionConfig) -> PairSample:
    """The true objects' boxes as the regions (training: the labels are exact, and jitter makes them loose)."""
    boxes = object_boxes(record, width, height)
    matched = torch.tensor([o.index for o in record.scene.objects], dtype=torch.long)
    pairs = touching_pairs(boxes, config.touch)
    return PairSample(record, boxes, matched, pairs, pair_labels(record, matched, pairs), width, height)


def pair_samples(root: Path, split: str | None, detector: RegionDetector, detector_sha: str, config: OcclusionConfig,
                 limit: int | None = None, progress: bool = True) -> list[PairSample]:
    c = detector.config
    return [pair_sample(record, regions, c.width, c.height, config)
            for record, regions in split_regions(root, split, detector, detector_sha, limit, progress)]
