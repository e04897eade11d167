"""The grasp detector as a :class:`~hitlgrasp.engine.trainer.TrainingTask`."""

from __future__ import annotations

import torch
from torch import Tensor, nn
from torchvision.transforms.v2 import ColorJitter

from hitlgrasp.data.grasp_dataset import GraspDataset, GraspSample
from hitlgrasp.engine.trainer import TrainingTask
from hitlgrasp.evaluation.grasp_eval import evaluate_grasps
from hitlgrasp.models.grasp_detector.config import GraspRunConfig
from hitlgrasp.models.grasp_detector.model import GraspDetector
from hitlgrasp.structures.scene import CLASSES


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


class GraspTask(TrainingTask):
    name = "grasp"
    metric = "R@1"

    def __init__(self, config: GraspRunConfig, val_set: GraspDataset | None):
        super().__init__(config)
        self.val_set = val_set
        j = config.train.colour_jitter
        self.jitter = ColorJitter(brightness=j, contrast=j, saturation=j) if j else None

    def build_model(self) -> nn.Module:
        return GraspDetector(self.config.model)

    def batch_loss(self, model: nn.Module, batch: list[GraspSample], generator: torch.Generator) -> dict[str, Tensor]:
        images = torch.stack([self.jitter(s.image) if self.jitter else s.image for s in batch])
        if not self.config.model.use_k:
            return model(images, [s.targets for s in batch], None, generator)
        targets, ks = zip(*(with_k(s, choose_k(s, generator, self.config.train.train_k)) for s in batch))
        return model(images, list(targets), list(ks), generator)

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
