"""Second stage: RoIAlign, C5 head, 19-way orientation (0 = not a grasp), box regression, surface."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn
from torchvision.models.detection._utils import BoxCoder, Matcher
from torchvision.ops import box_iou, roi_align

from hitlgrasp.models.grasp_detector.config import GraspDetectorConfig
from hitlgrasp.models.grasp_detector.kgpn import tiou
from hitlgrasp.structures.grasp import NUM_ANGLE_CLASSES


def square_context(boxes: Tensor, context: float) -> Tensor:
    centre = (boxes[:, :2] + boxes[:, 2:]) / 2
    half = (boxes[:, 2:] - boxes[:, :2]).max(dim=1, keepdim=True).values * (context / 2)
    return torch.cat([centre - half, centre + half], dim=1)


class GraspRoIHead(nn.Module):
    def __init__(self, c5: nn.Module, stride: int, config: GraspDetectorConfig):
        super().__init__()
        self.c5, self.scale = c5, 1.0 / stride
        self.roi_size, self.context, self.sampling = config.roi_size, config.roi_context, config.roi_sampling
        self.positives, self.negatives = config.roi_positives, config.roi_negatives
        self.tiou_threshold = config.tiou_threshold
        self.matcher = Matcher(config.iou_threshold, config.iou_threshold, allow_low_quality_matches=False)
        self.box_coder = BoxCoder((10.0, 10.0, 5.0, 5.0))
        self.orientation = nn.Linear(c5.out_dim, NUM_ANGLE_CLASSES)
        self.box = nn.Linear(c5.out_dim, 4)
        self.surface = nn.Linear(c5.out_dim, 1) if config.surface_head else None

    def features(self, fmap: Tensor, proposals: list[Tensor]) -> Tensor:
        """Pool a square around each proposal: its box is unrotated, the grasp may stand at any angle."""
        squares = [square_context(p, self.context) for p in proposals]
        pooled = roi_align(fmap, squares, self.roi_size, spatial_scale=self.scale, sampling_ratio=self.sampling,
                           aligned=True)
        return self.c5(pooled)

    def sample(self, proposals: list[Tensor], targets: list[dict[str, Tensor]], generator: torch.Generator | None):
        """Algorithm 1 for the second stage: 128 positives, 128 negatives per image."""
        rois, classes, box_targets, surfaces = [], [], [], []
        for props, target in zip(proposals, targets):
            gt = target["boxes"]
            props = torch.cat([props, gt]) if gt.numel() else props
            if gt.numel() == 0:
                matched = torch.full((len(props),), -1, dtype=torch.long, device=props.device)
            else:
                matched = self.matcher(box_iou(gt, props))
            positive = matched >= 0
            k = target.get("k")
            if k is not None and positive.any():
                idx = torch.nonzero(positive).squeeze(1)
                angles = target["angles"][matched[idx]]
                positive[idx[tiou(props[idx], angles, k) <= self.tiou_threshold]] = False
            pos_idx = torch.nonzero(positive).squeeze(1)
            neg_idx = torch.nonzero(~positive).squeeze(1)
            pos_idx = pos_idx[torch.randperm(len(pos_idx), generator=generator)[: self.positives]]
            neg_idx = neg_idx[torch.randperm(len(neg_idx), generator=generator)[: self.negatives]]
            keep = torch.cat([pos_idx, neg_idx])
            gt_idx = matched[pos_idx]
            cls = torch.zeros(len(keep), dtype=torch.long, device=props.device)
            cls[: len(pos_idx)] = target["classes"][gt_idx]
            rois.append(props[keep])
            classes.append(cls)
            box_targets.append(self.box_coder.encode_single(gt[gt_idx], props[pos_idx]) if len(pos_idx)
                               else props.new_zeros(0, 4))
            surfaces.append(target["surface"][gt_idx])
        return rois, classes, box_targets, surfaces

    def loss(self, fmap: Tensor, proposals: list[Tensor], targets: list[dict[str, Tensor]],
             generator: torch.Generator | None = None) -> dict[str, Tensor]:
        rois, classes, box_targets, surfaces = self.sample([p.detach() for p in proposals], targets, generator)
        feats = self.features(fmap, rois)
        cls = torch.cat(classes)
        logits = self.orientation(feats)
        losses = {"loss_orientation": F.cross_entropy(logits, cls)}
        positive = cls > 0
        n_pos = max(int(positive.sum()), 1)
        deltas = self.box(feats)[positive]
        losses["loss_grasp_box"] = F.smooth_l1_loss(deltas, torch.cat(box_targets), beta=1 / 9,
                                                    reduction="sum") / n_pos
        if self.surface is not None:
            surface_logits = self.surface(feats)[positive].squeeze(1)
            target = torch.cat(surfaces)
            losses["loss_surface"] = (F.binary_cross_entropy_with_logits(surface_logits, target, reduction="sum")
                                      / n_pos)
        return losses

    def predict(self, fmap: Tensor, proposals: list[Tensor]) -> list[dict[str, Tensor]]:
        """Per image: boxes, angle classes, grasp confidence, surface confidence and the ranking score."""
        feats = self.features(fmap, proposals)
        probs = F.softmax(self.orientation(feats), dim=1)
        angle_prob, angle_cls = probs[:, 1:].max(dim=1)
        grasp_conf = 1.0 - probs[:, 0]
        surface = (torch.sigmoid(self.surface(feats).squeeze(1)) if self.surface is not None
                   else torch.ones_like(grasp_conf))
        score = (grasp_conf + surface) / 2 if self.surface is not None else grasp_conf
        boxes = self.box_coder.decode_single(self.box(feats), torch.cat(proposals))
        out, start = [], 0
        for props in proposals:
            end = start + len(props)
            out.append({"boxes": boxes[start:end], "classes": angle_cls[start:end] + 1,
                        "angle_prob": angle_prob[start:end], "grasp_conf": grasp_conf[start:end],
                        "surface_conf": surface[start:end], "score": score[start:end]})
            start = end
        return out
