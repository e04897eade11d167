"""The occlusion reader as a :class:`~hitlgrasp.engine.trainer.TrainingTask`: cross entropy over the touching
pairs of each image's true boxes (jittered, with loose copies of some beside them), and over who each cell of a
pair's crop shows (the generated instance masks); each image mirrored at random and each pair read in a random
order, so that the reader learns neither a side nor an order. Validated on the detector's regions, by how well
"something lies on it" ranks the regions of covered objects above the others (AUC)."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from hitlgrasp.data.class_maps import depth_map, instance_map
from hitlgrasp.data.transforms import image_tensor
from hitlgrasp.engine.trainer import TrainingTask
from hitlgrasp.models.occlusion.config import OcclusionRunConfig
from hitlgrasp.models.occlusion.model import OcclusionNet, normalise, on_probabilities, owner_targets, touching_pairs
from hitlgrasp.models.occlusion.samples import PairSample, pair_labels


def rank_auc(scores: Tensor, positive: Tensor) -> float:
    """The probability that a positive scores above a negative (ties count half); 0.5 without both kinds."""
    pos, neg = scores[positive], scores[~positive]
    if not len(pos) or not len(neg):
        return 0.5
    above = (pos[:, None] > neg[None, :]).float().mean()
    ties = (pos[:, None] == neg[None, :]).float().mean()
    return float(above + ties / 2)


def occlusion_metrics(model: OcclusionNet, samples: list[PairSample]) -> dict[str, float]:
    """``covered_auc`` over the regions that match an object; ``pair_accuracy``, the share of touching pairs
    read right, and ``on_recall``, of the pairs where one lies on the other, those read so."""
    scores, covered, right, on_right, on_pairs, pairs = [], [], 0, 0, 0, 0
    for s in samples:
        image = image_tensor(s.record.load_image(), s.width, s.height)
        on = on_probabilities(model, image, s.boxes, depth_map(s.record, s.width, s.height) if model.config.depth
                              else None)
        matched = s.matched > 0
        if len(on):
            scores.append(on.amax(0)[matched])
            covered.append(s.covered[matched])
        for (i, j), label in zip(s.pairs.tolist(), s.labels.tolist()):
            read = 1 if on[i, j] >= 0.5 else 2 if on[j, i] >= 0.5 else 0
            right += read == label
            pairs += 1
            if label:
                on_pairs += 1
                on_right += read == label
    auc = rank_auc(torch.cat(scores), torch.cat(covered)) if scores else 0.5
    return {"covered_auc": 100.0 * auc, "pair_accuracy": 100.0 * right / max(1, pairs),
            "on_recall": 100.0 * on_right / max(1, on_pairs)}


class OcclusionTask(TrainingTask):
    name = "occlusion"
    metric = "covered_auc"

    def __init__(self, config: OcclusionRunConfig, val_set: list[PairSample]):
        super().__init__(config)
        self.val_set = val_set

    def build_model(self) -> nn.Module:
        return OcclusionNet(self.config.model)

    def batch_loss(self, model: nn.Module, batch: list[PairSample], generator: torch.Generator
                   ) -> dict[str, Tensor]:
        images, depths, boxes, pairs, labels, owners = [], [], [], [], [], []
        net = model.module if hasattr(model, "module") else model
        t = self.config.train
        for sample in batch:
            flip = bool(torch.rand((), generator=generator) < 0.5)
            # each box jittered, and a loose copy of some boxes beside them: two boxes on one object, neither on
            # the other (the detector's duplicates look like that)
            copies = torch.rand(len(sample.boxes), generator=generator) < t.duplicates
            b = torch.cat([jittered(sample.boxes, t.jitter, generator),
                           jittered(sample.boxes[copies], t.loose_jitter, generator)])
            matched = torch.cat([sample.matched, sample.matched[copies]])
            pair = touching_pairs(b, self.config.model.touch)
            if not len(pair):
                continue
            if flip:
                b = torch.stack([sample.width - b[:, 2], b[:, 1], sample.width - b[:, 0], b[:, 3]], 1)
            swap = torch.rand(len(pair), generator=generator) < 0.5
            ordered = torch.where(swap[:, None], pair.flip(1), pair)
            images.append(image_tensor(sample.record.load_image(), sample.width, sample.height, flip))
            if net.config.depth:
                depths.append(depth_map(sample.record, sample.width, sample.height, flip))
            pairs.append(ordered)
            labels.append(pair_labels(sample.record, matched, ordered))
            boxes.append(b)
            objects = matched[ordered]
            seen = instance_map(sample.record, sample.width, sample.height, flip)
            cells = owner_targets(seen, net.squares(b[ordered[:, 0]], b[ordered[:, 1]]), objects[:, 0], objects[:, 1],
                                  net.owner_cells)
            # only where both regions are objects, and two of them, is "who shows here" a question
            cells[~((objects > 0).all(1) & (objects[:, 0] != objects[:, 1]))] = -100
            owners.append(cells)
        if not images:
            zero = sum(p.sum() for p in model.parameters()) * 0.0
            return {"loss_on": zero, "loss_owner": zero}
        reading = model(normalise(torch.stack(images)), boxes, pairs, torch.stack(depths) if depths else None)
        targets = torch.cat(owners)
        owner = F.cross_entropy(reading.owners, targets) if (targets >= 0).any() else reading.owners.sum() * 0.0
        return {"loss_on": F.cross_entropy(reading.logits, torch.cat(labels)),
                "loss_owner": self.config.train.owner_weight * owner}

    def validate(self, model: nn.Module) -> dict[str, float]:
        if not self.val_set:
            return {}
        limit = self.config.train.validation_images
        net = model.module if hasattr(model, "module") else model
        return occlusion_metrics(net, self.val_set[:limit] if limit else self.val_set)


def jittered(boxes: Tensor, spread: float, generator: torch.Generator) -> Tensor:
    """Each box's corners moved by a normal draw of ``spread`` times its size, so that loose boxes read as well."""
    size = (boxes[:, 2:] - boxes[:, :2]).clamp(min=1.0).repeat(1, 2)
    return boxes + size * spread * torch.randn(boxes.shape, generator=generator)
