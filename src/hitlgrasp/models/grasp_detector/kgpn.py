"""K-GPN: fuse the grounded box k into the visual feature, and sample proposals with Algorithm 1.

A proposal is positive only when iou(g, g_gt) > 0.5 and tiou(g, k) = |g ∩ k| / |g| > 0.5.
Here g is the proposal turned to its matched ground truth's angle, since a grasp
box alone carries no rotation; |g ∩ k| / |g| is measured on a grid of points.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor, nn
from torch.nn import functional as F
from torchvision.models.detection.anchor_utils import AnchorGenerator
from torchvision.models.detection.rpn import RegionProposalNetwork, RPNHead

K_CHANNELS = 6  # inside-k mask, four normalised distances to k's sides, "k given" flag

_GRID_U = torch.linspace(-0.5, 0.5, 7)
_GRID_V = torch.linspace(-0.5, 0.5, 3)


def tiou(boxes: Tensor, angles_deg: Tensor, k: Tensor) -> Tensor:
    """Share of each rotated grasp rectangle (axis box + angle) that lies inside box ``k``; shape (N,)."""
    if boxes.numel() == 0:
        return boxes.new_zeros(0)
    centre = (boxes[:, :2] + boxes[:, 2:]) / 2
    w = (boxes[:, 2] - boxes[:, 0]).unsqueeze(1)
    h = (boxes[:, 3] - boxes[:, 1]).unsqueeze(1)
    theta = angles_deg * (math.pi / 180)
    cos, sin = torch.cos(theta).unsqueeze(1), torch.sin(theta).unsqueeze(1)
    u = _GRID_U.to(boxes).repeat(len(_GRID_V)).unsqueeze(0) * w  # along the opening
    v = _GRID_V.to(boxes).repeat_interleave(len(_GRID_U)).unsqueeze(0) * h  # along the jaws
    x = centre[:, :1] + u * cos + v * sin
    y = centre[:, 1:] - u * sin + v * cos
    inside = (x >= k[0]) & (x <= k[2]) & (y >= k[1]) & (y <= k[3])
    return inside.float().mean(dim=1)


def positives_inside_k(positive: Tensor, boxes: Tensor, matched: Tensor, target: dict[str, Tensor],
                       threshold: float) -> Tensor:
    """Algorithm 1's second condition, for both stages: of the ``positive`` boxes (a bool mask), those whose
    rectangle, turned to its matched ground truth's angle, lies more than ``threshold`` inside k. Without a k
    in ``target`` every positive stays. The object's labelled box (``k_truth``) decides, where training
    hands the model another box of it as k."""
    k = target.get("k_truth", target.get("k"))
    if k is None or not positive.any():
        return positive
    idx = torch.nonzero(positive).squeeze(1)
    kept = positive.clone()
    kept[idx[tiou(boxes[idx], target["angles"][matched[idx]], k) <= threshold]] = False
    return kept


def knowledge_map(k_boxes: list[Tensor | None], height: int, width: int, stride: int, image_size: tuple[int, int],
                  device: torch.device) -> Tensor:
    """(B, 6, H, W) channels that tell every feature cell where the grounded box is."""
    img_w, img_h = image_size
    ys = (torch.arange(height, device=device, dtype=torch.float32) + 0.5) * stride
    xs = (torch.arange(width, device=device, dtype=torch.float32) + 0.5) * stride
    gy, gx = torch.meshgrid(ys, xs, indexing="ij")
    maps = []
    for k in k_boxes:
        if k is None:
            maps.append(torch.zeros(K_CHANNELS, height, width, device=device))
            continue
        x1, y1, x2, y2 = k.to(device)
        inside = ((gx >= x1) & (gx <= x2) & (gy >= y1) & (gy <= y2)).float()
        maps.append(torch.stack([inside, (gx - x1) / img_w, (gy - y1) / img_h, (x2 - gx) / img_w,
                                 (y2 - gy) / img_h, torch.ones_like(gx)]))
    return torch.stack(maps)


class KnowledgeFusion(nn.Module):
    """Concatenate [visual | knowledge map] and mix them with a 3x3 conv; without k it is a plain conv.

    The conv is linear in its input, so it splits into the image's part and k's part: a re-plan with
    another k (:meth:`visual_part` once per image, then :meth:`with_k`) convolves only the 6 k channels."""

    def __init__(self, in_channels: int, use_k: bool):
        super().__init__()
        self.use_k = use_k
        extra = K_CHANNELS if use_k else 0
        self.in_channels = self.out_channels = in_channels
        self.mix = nn.Sequential(nn.Conv2d(in_channels + extra, in_channels, 3, padding=1), nn.ReLU(inplace=True))

    def forward(self, z: Tensor, k_boxes: list[Tensor | None], stride: int, image_size: tuple[int, int]) -> Tensor:
        if self.use_k:
            k = knowledge_map(k_boxes, z.shape[2], z.shape[3], stride, image_size, z.device)
            z = torch.cat([z, k], dim=1)
        return self.mix(z)

    def visual_part(self, z: Tensor) -> Tensor:
        """The conv of the visual channels alone, bias included (before the ReLU)."""
        conv = self.mix[0]
        return F.conv2d(z, conv.weight[:, :self.in_channels], conv.bias, padding=conv.padding)

    def with_k(self, visual: Tensor, k_boxes: list[Tensor | None], stride: int, image_size: tuple[int, int]
               ) -> Tensor:
        """:meth:`forward` from :meth:`visual_part`: the same map, up to float rounding."""
        if not self.use_k:
            return F.relu(visual)
        conv = self.mix[0]
        k = knowledge_map(k_boxes, visual.shape[2], visual.shape[3], stride, image_size, visual.device)
        return F.relu(visual + F.conv2d(k, conv.weight[:, self.in_channels:], padding=conv.padding))


class KnowledgeGuidedRPN(RegionProposalNetwork):
    """torchvision's RPN with Algorithm 1's labelling: positives also need tiou(g, k) above the threshold."""

    def __init__(self, *args, tiou_threshold: float = 0.5, **kwargs):
        super().__init__(*args, **kwargs)
        self.tiou_threshold = tiou_threshold

    def assign_targets_to_anchors(self, anchors: list[Tensor], targets: list[dict[str, Tensor]]):
        labels, matched_boxes = [], []
        for anchors_per_image, target in zip(anchors, targets):
            gt = target["boxes"]
            if gt.numel() == 0:
                labels.append(torch.zeros(len(anchors_per_image), device=anchors_per_image.device))
                matched_boxes.append(torch.zeros_like(anchors_per_image))
                continue
            matched = self.proposal_matcher(self.box_similarity(gt, anchors_per_image))
            label = (matched >= 0).float()
            label[matched == self.proposal_matcher.BELOW_LOW_THRESHOLD] = 0.0
            label[matched == self.proposal_matcher.BETWEEN_THRESHOLDS] = -1.0
            positive = label > 0
            inside = positives_inside_k(positive, anchors_per_image, matched, target, self.tiou_threshold)
            label[positive & ~inside] = 0.0
            labels.append(label)
            matched_boxes.append(gt[matched.clamp(min=0)])
        return labels, matched_boxes


def build_kgpn(in_channels: int, sizes: tuple[int, ...], ratios: tuple[float, ...], batch_per_image: int,
               pre_nms: dict[str, int], post_nms: dict[str, int], nms: float, iou_threshold: float,
               tiou_threshold: float) -> KnowledgeGuidedRPN:
    anchors = AnchorGenerator(sizes=(tuple(sizes),), aspect_ratios=(tuple(ratios),))
    head = RPNHead(in_channels, anchors.num_anchors_per_location()[0])
    return KnowledgeGuidedRPN(anchors, head, fg_iou_thresh=iou_threshold, bg_iou_thresh=0.3,
                              batch_size_per_image=batch_per_image, positive_fraction=0.5,
                              pre_nms_top_n=pre_nms, post_nms_top_n=post_nms, nms_thresh=nms,
                              tiou_threshold=tiou_threshold)
