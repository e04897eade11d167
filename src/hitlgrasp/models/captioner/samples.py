"""The captioner's view of a split: each image's cached regions, its target sentences and its scene.

Targets are the scene's grasp descriptions (the subject is collision-free) in the robot phrasing, what the
robot should say before it picks. The scene and its graph come along, for the subject-weighted reward and
for judging generated sentences with the sentence checker.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from torch import Tensor

from hitlgrasp.data.records import SceneRecord
from hitlgrasp.language.words import swap_left_right
from hitlgrasp.models.region_detector.cache import split_regions
from hitlgrasp.models.region_detector.inputs import region_inputs
from hitlgrasp.models.region_detector.model import RegionDetector, Regions


@dataclass
class CaptionSample:
    record: SceneRecord
    regions: Tensor  # (N, input_dim) region inputs
    targets: list[str]
    mirrored: bool = False  # regions of the mirrored image, targets with left and right swapped
    # the regions' boxes, classes and scores, for region_check (their vectors only where a relation check reads them)
    detected: Regions | None = None

    def in_scene(self, text: str) -> str:
        """A sentence about this sample's image as a sentence about the record's scene (the checker's)."""
        return swap_left_right(text) if self.mirrored else text

    @property
    def image_id(self) -> str:
        return self.record.image_id


def grasp_targets(record: SceneRecord) -> list[str]:
    """The robot-phrased descriptions whose subject can be picked without disturbing another object."""
    return [d.text for d in record.descriptions("robot") if d.grasp]


def caption_samples(root: Path, split: str, detector: RegionDetector, detector_sha: str, class_features: bool,
                    limit: int | None = None, progress: bool = True, mirrored: bool = False,
                    keep_vectors: bool = False) -> list[CaptionSample]:
    """Every image of the split (the first ``limit``), with its regions detected once and cached; the
    mirrored images with their targets' left and right swapped when ``mirrored``; ``keep_vectors``: the detected
    regions keep their vectors, which the scene graphs of a relation check read."""
    c = detector.config
    return [CaptionSample(record, region_inputs(regions, c.width, c.height, class_features),
                          [swap_left_right(t) for t in grasp_targets(record)] if mirrored else grasp_targets(record),
                          mirrored, Regions(regions.boxes, regions.labels, regions.scores,
                                            regions.features if keep_vectors else regions.features[:, :0],
                                            regions.class_scores))
            for record, regions in split_regions(root, split, detector, detector_sha, limit, progress, mirrored)]
