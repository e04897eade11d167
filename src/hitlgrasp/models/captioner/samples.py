"""The captioner's view of a split: each image's cached regions, its target sentences and its scene.

Targets are the scene's grasp descriptions (the subject is collision-free) in the robot phrasing, what the
robot should say before it picks. The scene and its graph come along, for the subject-weighted reward and
for judging generated sentences with the sentence checker.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import torch
from torch import Tensor

from hitlgrasp.data.detection_dataset import DetectionDataset
from hitlgrasp.data.records import SceneRecord
from hitlgrasp.models.captioner.regions import cached_regions, file_sha256, region_inputs
from hitlgrasp.models.region_detector.model import RegionDetector
from hitlgrasp.paths import PROJECT_ROOT


@dataclass
class CaptionSample:
    record: SceneRecord
    regions: Tensor  # (N, input_dim) region inputs
    targets: list[str]

    @property
    def image_id(self) -> str:
        return self.record.image_id


def grasp_targets(record: SceneRecord) -> list[str]:
    """The robot-phrased descriptions whose subject can be picked without disturbing another object."""
    return [d.text for d in record.descriptions("robot") if d.grasp]


def detector_path(name: str) -> Path:
    """A checkpoint stem named in a config: absolute, or relative to the project (the committed weights)."""
    path = Path(name)
    return path if path.is_absolute() or path.exists() else PROJECT_ROOT / path


def load_detector(name: str) -> tuple[RegionDetector, str]:
    """The region detector a captioner config names and the sha256 of its weights."""
    from hitlgrasp.engine.checkpoint import paths
    from hitlgrasp.registry import checkpoint_stem, load

    loaded = load(detector_path(name))
    if loaded.spec.name != "detector":
        raise ValueError(f"{name} is a {loaded.spec.name} checkpoint, not a region detector")
    return loaded.model, file_sha256(paths(checkpoint_stem(detector_path(name)))[0])


def caption_samples(root: Path, split: str, detector: RegionDetector, detector_sha: str, class_features: bool,
                    limit: int | None = None, progress: bool = True) -> list[CaptionSample]:
    """Every image of the split (the first ``limit``), with its regions detected once and cached."""
    c = detector.config
    data = DetectionDataset(root, split, c.width, c.height)
    count = min(limit or len(data), len(data))
    records = [data.records[i] for i in range(count)]

    def load_images(indices: list[int]) -> Tensor:
        return torch.stack([data[i].image for i in indices])

    found = cached_regions(detector, detector_sha, [r.image_path for r in records], load_images,
                           progress=progress)
    return [CaptionSample(record, region_inputs(regions, c.width, c.height, class_features), grasp_targets(record))
            for record, regions in zip(records, found)]
