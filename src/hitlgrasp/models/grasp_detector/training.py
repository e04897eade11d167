"""The grasp detector as a :class:`~hitlgrasp.engine.trainer.TrainingTask`."""

from __future__ import annotations

from pathlib import Path

import torch
from torch import Tensor, nn
from torchvision.transforms.v2 import ColorJitter

from hitlgrasp.data.grasp_dataset import GraspDataset, GraspSample
from hitlgrasp.engine.trainer import TrainingTask
from hitlgrasp.evaluation.grasp_eval import evaluate_grasps
from hitlgrasp.models.box_geometry import most_overlapping
from hitlgrasp.models.grasp_detector.config import GraspRunConfig
from hitlgrasp.models.grasp_detector.model import GraspDetector
from hitlgrasp.models.grasp_detector.object_context import UNKNOWN_CLASS
from hitlgrasp.structures.scene import CLASSES

RegionBoxes = dict[tuple[str, bool], Tensor]  # (image id, mirrored) -> the region detector's boxes, K-GPN pixels


def choose_k(sample: GraspSample, generator: torch.Generator, among: str = "free") -> int | None:
    """The grounded object during training, as a position in ``sample.object_*``: a random object with
    grasps, collision-free ones only when ``among`` is "free" (any object if none is); "any" also trains
    on objects something rests on."""
    candidates = sample.positions_with_grasps()
    pool = (sample.free_positions_with_grasps() if among == "free" else []) or candidates
    if not pool:
        return None
    return pool[int(torch.randint(len(pool), (1,), generator=generator))]


def with_k(sample: GraspSample, position: int | None) -> tuple[dict[str, Tensor], Tensor | None]:
    """(targets, k box) for one training image; the targets also name k's class, for the object context's
    auxiliary classifier."""
    if position is None:
        return sample.targets, None
    k_class = torch.tensor(CLASSES.index(sample.class_name(position)))
    return {**sample.targets, "k_class": k_class}, sample.object_boxes[position]


def detected_box(regions: Tensor | None, k: Tensor, min_iou: float = 0.5) -> Tensor | None:
    """Of a region detector's boxes, the one that overlaps the labelled box ``k`` most, if by ``min_iou``."""
    best = None if regions is None else most_overlapping(regions, k, min_iou)
    return None if best is None else regions[best]


def training_region_boxes(data: Path, config: GraspRunConfig) -> RegionBoxes:
    """The region detector's boxes (``train.k_detector``) of every training image and its mirror image, in
    K-GPN's input pixels; detected once and cached (region_detector/cache.py)."""
    m = config.model
    return {(image_id, mirrored): boxes
            for mirrored in (False, True)
            for image_id, boxes in split_region_boxes(data, "train", config.train.k_detector, m.width, m.height,
                                                      mirrored).items()}


def split_region_boxes(data: Path, split: str, detector_name: str | Path, width: int, height: int,
                       mirrored: bool = False) -> dict[str, Tensor]:
    """Each image's boxes from the region detector ``detector_name`` (of the mirror images with
    ``mirrored``), scaled to a ``width`` x ``height`` input; detected once and cached."""
    from hitlgrasp.models.region_detector.cache import load_detector, split_regions

    detector, sha = load_detector(detector_name)
    c = detector.config
    scale = torch.tensor([width / c.width, height / c.height] * 2)
    return {record.image_id: regions.boxes.float() * scale
            for record, regions in split_regions(data, split, detector, sha, mirrored=mirrored)}


class GraspTask(TrainingTask):
    name = "grasp"
    metric = "R@1"

    def __init__(self, config: GraspRunConfig, val_set: GraspDataset | None, region_boxes: RegionBoxes | None = None):
        super().__init__(config)
        self.val_set, self.region_boxes = val_set, region_boxes
        j = config.train.colour_jitter
        self.jitter = ColorJitter(brightness=j, contrast=j, saturation=j) if j else None

    def build_model(self) -> nn.Module:
        return GraspDetector(self.config.model)

    def batch_loss(self, model: nn.Module, batch: list[GraspSample], generator: torch.Generator) -> dict[str, Tensor]:
        images = torch.stack([self.jitter(s.image) if self.jitter else s.image for s in batch])
        if not self.config.model.use_k:
            return model(images, [s.targets for s in batch], None, generator)
        targets, ks = zip(*(self._with_k(s, generator) for s in batch))
        return model(images, list(targets), list(ks), generator)

    def _with_k(self, sample: GraspSample, generator: torch.Generator) -> tuple[dict[str, Tensor], Tensor | None]:
        """:func:`with_k`; with ``train.k_from_regions`` that share of the images get the region detector's
        box of the chosen object as k, the labelled box staying in the targets (``k_truth``) for Algorithm 1."""
        targets, k = with_k(sample, choose_k(sample, generator, self.config.train.train_k))
        if k is not None and self.config.model.class_input:
            withheld = float(torch.rand((), generator=generator)) < self.config.train.class_dropout
            targets = {**targets, "k_class_input": torch.tensor(UNKNOWN_CLASS) if withheld else targets["k_class"]}
        share = self.config.train.k_from_regions
        if k is None or not share or self.region_boxes is None:
            return targets, k
        if float(torch.rand((), generator=generator)) >= share:
            return targets, k
        found = detected_box(self.region_boxes.get((sample.image_id, sample.flipped)), k)
        return (targets, k) if found is None else ({**targets, "k_truth": k}, found)

    def validate(self, model: nn.Module) -> dict[str, float]:
        """K-GPN: oracle R@1. End2End: R@1 on any collision-free object, since which object the test
        designates is something it cannot learn, and picking checkpoints on that guess would add noise."""
        if self.val_set is None or len(self.val_set) == 0:
            return {}
        use_k = self.config.model.use_k
        limit = self.config.train.validation_images
        count = len(self.val_set) if limit is None else min(limit, len(self.val_set))
        metrics = evaluate_grasps(model, (self.val_set[i] for i in range(count)), "oracle" if use_k else "end2end",
                                  batch_size=self.config.eval.batch_size, any_free=not use_k,
                                  flip_test=self.config.eval.flip_test)
        return {k: metrics[k] for k in ("R@1", "R@5", "P@1")}
