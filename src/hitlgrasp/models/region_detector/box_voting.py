"""Box voting (Gidaris and Komodakis 2015): the boxes that NMS suppresses are votes for where the kept one's
edges are.

Faster R-CNN's box head regresses a box per proposal and class, and per-class NMS keeps the best-scored of
each cluster of overlapping boxes, whose own edges may be the cluster's least precise. The score-weighted
mean of the cluster places them better: a small flat object whose best box had IoU 0.45 with it often
gets one over 0.5. It changes no score, no class and no count of detections, only where the boxes lie.
The detector can vote its detections' boxes, or only the boxes its crop classifier crops
(``model.box_voting``: a better placed crop is named better, while the detections keep the box head's boxes).
"""

from __future__ import annotations

import torch
from torch import Tensor
from torchvision.models.detection.roi_heads import RoIHeads
from torchvision.ops import boxes as box_ops


def voted_boxes(kept: Tensor, kept_labels: Tensor, boxes: Tensor, scores: Tensor, labels: Tensor,
                min_iou: float) -> Tensor:
    """(K, 4): each kept box as the score-weighted mean of the candidate ``boxes`` of its label that overlap
    it with IoU at least ``min_iou`` (the kept box is one of them)."""
    if not len(kept):
        return kept
    votes = (box_ops.box_iou(kept, boxes) >= min_iou) & (kept_labels[:, None] == labels[None])
    weights = votes.float() * scores[None]
    return (weights @ boxes) / weights.sum(1, keepdim=True).clamp(min=1e-12)


class VotingRoIHeads(RoIHeads):
    """torchvision's RoIHeads with its detections' boxes voted after the per-class NMS; the steps before the
    vote are torchvision's ``postprocess_detections`` (torchvision 0.29), which keeps no suppressed boxes.

    With ``detections_voted`` the detections are the voted boxes; without it they are the box head's own, and
    the voted ones of the last call wait in ``voted``, one tensor per image in the detections' order, for a
    reader of its own (the crop classifier)."""

    detections_voted = True
    voted: list[Tensor] = []

    def postprocess_detections(self, class_logits: Tensor, box_regression: Tensor, proposals: list[Tensor],
                               image_shapes: list[tuple[int, int]]) -> tuple[list[Tensor], list[Tensor], list[Tensor]]:
        num_classes = class_logits.shape[-1]
        per_image = [len(p) for p in proposals]
        all_boxes = self.box_coder.decode(box_regression, proposals).split(per_image, 0)
        all_scores = torch.softmax(class_logits, -1).split(per_image, 0)
        out_boxes, out_scores, out_labels, self.voted = [], [], [], []
        for boxes, scores, shape in zip(all_boxes, all_scores, image_shapes):
            boxes = box_ops.clip_boxes_to_image(boxes, shape)
            labels = torch.arange(num_classes, device=scores.device).view(1, -1).expand_as(scores)
            # every class but the background is a candidate of its own
            boxes, scores, labels = boxes[:, 1:].reshape(-1, 4), scores[:, 1:].reshape(-1), labels[:, 1:].reshape(-1)
            keep = torch.where(scores > self.score_thresh)[0]
            boxes, scores, labels = boxes[keep], scores[keep], labels[keep]
            keep = box_ops.remove_small_boxes(boxes, min_size=1e-2)
            boxes, scores, labels = boxes[keep], scores[keep], labels[keep]
            keep = box_ops.batched_nms(boxes, scores, labels, self.nms_thresh)[:self.detections_per_img]
            self.voted.append(voted_boxes(boxes[keep], labels[keep], boxes, scores, labels, self.nms_thresh))
            out_boxes.append(self.voted[-1] if self.detections_voted else boxes[keep])
            out_scores.append(scores[keep])
            out_labels.append(labels[keep])
        return out_boxes, out_scores, out_labels
