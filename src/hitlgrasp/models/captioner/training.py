"""The captioner as a :class:`~hitlgrasp.engine.trainer.TrainingTask`: cross entropy, then self-critical
sequence training (Rennie et al. 2017) with the CIDEr-D reward weighted by subjects (the paper's change)."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import torch
from torch import Tensor, nn

from hitlgrasp.engine.trainer import TrainingTask
from hitlgrasp.evaluation.caption_eval import caption_metrics, judge
from hitlgrasp.models.captioner.config import CaptionerRunConfig
from hitlgrasp.models.captioner.model import Caption, Captioner, pad_regions
from hitlgrasp.models.captioner.region_check import explain_batch
from hitlgrasp.models.captioner.reward import CorpusCiderD, subject_is_free, weighted_rewards
from hitlgrasp.models.captioner.samples import CaptionSample


def explain_samples(model: Captioner, samples: list[CaptionSample], batch_size: int = 16) -> Iterator[Caption]:
    """The explanation of each sample, in order (``region_check.explain_batch``)."""
    model.eval()
    for start in range(0, len(samples), batch_size):
        batch = samples[start:start + batch_size]
        yield from explain_batch(model, [s.regions for s in batch], [s.detected for s in batch])


class CaptionerTask(TrainingTask):
    name = "captioner"
    metric = "accuracy"

    def __init__(self, config: CaptionerRunConfig, train_set: list[CaptionSample], val_set: list[CaptionSample]):
        super().__init__(config)
        self.val_set = val_set
        self.cider = CorpusCiderD([s.targets for s in train_set]) if config.train.phase == "scst" else None

    def build_model(self) -> nn.Module:
        return Captioner(self.config.model)

    def batch_loss(self, model: nn.Module, batch: list[CaptionSample], generator: torch.Generator
                   ) -> dict[str, Tensor]:
        captioner: Captioner = model.module if hasattr(model, "module") else model
        regions, padding = pad_regions([s.regions for s in batch])
        encoded = captioner.encode(regions, padding)
        if self.config.train.phase == "xe":
            return {"loss_xe": self._cross_entropy(captioner, encoded, padding, batch, generator)}
        return self._self_critical(captioner, encoded, padding, batch, generator)

    def _cross_entropy(self, captioner: Captioner, encoded: list[Tensor], padding: Tensor,
                       batch: list[CaptionSample], generator: torch.Generator) -> Tensor:
        targets, owners = [], []
        per_image = self.config.train.targets_per_image
        for i, sample in enumerate(batch):
            order = torch.randperm(len(sample.targets), generator=generator)[:per_image].tolist()
            targets += [captioner.token_ids(sample.targets[j]) for j in order]
            owners += [i] * len(order)
        if not targets:
            return encoded[-1].sum() * 0.0
        return captioner.teacher_forced_loss(encoded, padding, targets, torch.tensor(owners))

    def _self_critical(self, captioner: Captioner, encoded: list[Tensor], padding: Tensor,
                       batch: list[CaptionSample], generator: torch.Generator) -> dict[str, Tensor]:
        count = self.config.train.samples_per_image
        ids = captioner.sample(encoded, padding, count, generator)
        taken, _ = captioner.sequence_log_probabilities(encoded, padding, ids,
                                                        torch.arange(len(batch)).repeat_interleave(count))
        log_probability = taken.sum(1)
        texts = [captioner.text(row) for row in ids]
        owners = [s for s in batch for _ in range(count)]
        cider = self.cider.scores(texts, [s.targets for s in owners])
        mode = self.config.train.subject_reward
        if mode == "checked":
            verdicts = [judge(s.in_scene(t), s.record) for t, s in zip(texts, owners)]
            free = np.array([v[1] for v in verdicts], dtype=np.float64)
            checked = np.array([v[0] for v in verdicts], dtype=np.float64)
        else:
            free = np.array([subject_is_free(s.in_scene(t), s.record.scene, s.record.lvmrd.graph)
                             for t, s in zip(texts, owners)],
                            dtype=np.float64)
            checked = None
        reward = torch.from_numpy(weighted_rewards(cider, free, mode, checked)).float()
        reward = reward.view(len(batch), count)
        advantage = (reward - reward.mean(1, keepdim=True)).view(-1)  # the image's mean sample is the baseline
        loss = -(advantage * log_probability).mean()
        return {"loss_scst": loss}

    def validate(self, model: nn.Module) -> dict[str, float]:
        if not self.val_set:
            return {}
        limit = self.config.train.validation_images
        samples = self.val_set[:limit] if limit else self.val_set
        captioner = model.module if hasattr(model, "module") else model
        captions = explain_samples(captioner, samples)
        m = caption_metrics((s.record, c.text, s.targets) for s, c in zip(samples, captions))
        return {"accuracy": m["accuracy"], "subject_accuracy": m["subject_accuracy"], "CIDEr-D": m["CIDEr-D"]}
