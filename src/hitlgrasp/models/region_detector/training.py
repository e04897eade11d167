"""The region detector as a :class:`~hitlgrasp.engine.trainer.TrainingTask`."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import torch
from torch import Tensor, nn

from hitlgrasp.data.detection_dataset import DetectionDataset, DetectionSample
from hitlgrasp.engine.checkpoint import load_weights_but
from hitlgrasp.engine.trainer import TrainingTask
from hitlgrasp.evaluation.detection_eval import mean_average_precision
from hitlgrasp.models.region_detector.config import RegionDetectorRunConfig
from hitlgrasp.models.region_detector.model import RegionDetector


def detections(model: RegionDetector, data: DetectionDataset, count: int, batch_size: int = 4
               ) -> Iterator[tuple[Tensor, ...]]:
    """(boxes, classes, scores, true boxes, true classes) for the first ``count`` images of ``data``."""
    model.eval()
    for start in range(0, count, batch_size):
        samples = [data[i] for i in range(start, min(start + batch_size, count))]
        for sample, regions in zip(samples, model.detect(torch.stack([s.image for s in samples]))):
            yield regions.boxes, regions.labels, regions.scores, sample.boxes, sample.classes


def load_detector_weights(model: RegionDetector, checkpoint: Path) -> None:
    """A trained detector's weights into ``model``, leaving its crop classifier as it is (a checkpoint that
    has one too, such as the committed detector, gives only its detector); CheckpointError when the
    checkpoint is not a detector of this model's settings."""
    from hitlgrasp.registry import checkpoint_stem

    load_weights_but(model, checkpoint_stem(checkpoint), "crop_classifier", "train.detector_from")


class RegionDetectorTask(TrainingTask):
    """Every object of every training image (and its mirror image); keeps the best val mAP@0.5."""

    name = "detector"
    metric = "mAP@0.5"

    def __init__(self, config: RegionDetectorRunConfig, val_set: DetectionDataset | None):
        super().__init__(config)
        self.val_set = val_set

    @property
    def crop_stage(self) -> bool:
        return self.config.train.stage == "crop_classifier"

    def build_model(self) -> nn.Module:
        """The detector; in the crop classifier's stage, with the frozen weights of ``train.detector_from``."""
        model = RegionDetector(self.config.model)
        if self.crop_stage:
            load_detector_weights(model, Path(self.config.train.detector_from))
            for parameter in model.detector_parameters():
                parameter.requires_grad_(False)
        return model

    def batch_loss(self, model: nn.Module, batch: list[DetectionSample],
                   generator: torch.Generator) -> dict[str, Tensor]:
        if self.crop_stage:
            inner = getattr(model, "module", model)  # under DistributedDataParallel
            return inner.crop_loss(torch.stack([s.image for s in batch]), [s.targets for s in batch], generator)
        maps = [s.class_map for s in batch]
        class_maps = torch.stack(maps) if maps and all(m is not None for m in maps) else None
        return model(torch.stack([s.image for s in batch]), [s.targets for s in batch], class_maps,
                     self.config.train.class_map_weight)

    def validate(self, model: nn.Module) -> dict[str, float]:
        if self.val_set is None or len(self.val_set) == 0:
            return {}
        limit = self.config.train.validation_images
        count = len(self.val_set) if limit is None else min(limit, len(self.val_set))
        detector = model.module if hasattr(model, "module") else model
        result = mean_average_precision(detections(detector, self.val_set, count), self.config.eval.iou)
        return {"mAP@0.5": result["mAP"]}
