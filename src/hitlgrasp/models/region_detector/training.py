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


def load_vector_stage_start(model: RegionDetector, checkpoint: Path) -> None:
    """A trained detector's weights into ``model`` (with ``model.vector_head``), whose vector head is then the
    checkpoint's own, or, from a detector without one, a copy of its box head as the detector trained it; and
    likewise ``model.vector_backbone``, where the model has one, from the checkpoint's encoder."""
    from safetensors.torch import load_file

    from hitlgrasp.engine.checkpoint import paths
    from hitlgrasp.registry import checkpoint_stem

    stem = checkpoint_stem(checkpoint)
    vector_parts = ("vector_head", "vector_backbone") if model.vector_backbone is not None else ("vector_head",)
    load_weights_but(model, stem, vector_parts, "train.detector_from")
    tensors = load_file(str(paths(stem)[0]))
    copies = {"vector_head": model.detector.roi_heads.box_head, "vector_backbone": model.detector.backbone}
    for part in vector_parts:
        prefix = f"model.{part}."
        own = {k[len(prefix):]: v.float() for k, v in tensors.items() if k.startswith(prefix)}
        getattr(model, part).load_state_dict(own or copies[part].state_dict())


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
        """The detector; in a later stage (the crop classifier's, the box head's, the encoder's), with the
        weights of ``train.detector_from``, all frozen but what the stage trains."""
        model = RegionDetector(self.config.model)
        stage = self.config.train.stage
        if stage == "detector":
            return model
        if stage == "crop_classifier":
            load_detector_weights(model, Path(self.config.train.detector_from))
        else:
            load_vector_stage_start(model, Path(self.config.train.detector_from))
        trained = set(map(id, model.trained_parameters(stage)))
        for parameter in model.parameters():
            parameter.requires_grad_(id(parameter) in trained)
        return model

    def batch_loss(self, model: nn.Module, batch: list[DetectionSample],
                   generator: torch.Generator) -> dict[str, Tensor]:
        images, targets = torch.stack([s.image for s in batch]), [s.targets for s in batch]
        inner = getattr(model, "module", model)  # under DistributedDataParallel
        if self.crop_stage:
            return inner.crop_loss(images, targets, generator)
        if self.config.train.stage == "box_head":
            return inner.box_head_loss(images, targets)
        # "detector" and "encoder": the detector's own losses
        maps = [s.class_map for s in batch]
        class_maps = torch.stack(maps) if maps and all(m is not None for m in maps) else None
        return model(images, targets, class_maps, self.config.train.class_map_weight)

    def validate(self, model: nn.Module) -> dict[str, float]:
        if self.val_set is None or len(self.val_set) == 0:
            return {}
        limit = self.config.train.validation_images
        count = len(self.val_set) if limit is None else min(limit, len(self.val_set))
        detector = model.module if hasattr(model, "module") else model
        result = mean_average_precision(detections(detector, self.val_set, count), self.config.eval.iou)
        return {"mAP@0.5": result["mAP"]}
