"""How one box lies relative to another, for the models that reason about pairs of detected regions.

The scene graph starts its edge states from it, and the captioner's encoder biases its attention with it, so
that "left of", "on" and "under" are comparisons those models can make rather than something they must infer
from each region's absolute position.
"""

from __future__ import annotations

import torch
from torch import Tensor
from torchvision.ops import box_iou

PAIR_GEOMETRY = 9


def relative_geometry(subject: Tensor, obj: Tensor) -> Tensor:
    """(..., 9) for (..., 4) x1, y1, x2, y2 boxes: the object's centre offset (in subject widths and heights,
    signed, so left and right differ) and log size ratio relative to the subject, their IoU, the overlap as a
    share of each box, and both centres' heights in the image."""
    s, o = torch.broadcast_tensors(subject, obj)
    sw, sh = (s[..., 2] - s[..., 0]).clamp(min=1e-3), (s[..., 3] - s[..., 1]).clamp(min=1e-3)
    ow, oh = (o[..., 2] - o[..., 0]).clamp(min=1e-3), (o[..., 3] - o[..., 1]).clamp(min=1e-3)
    dx = ((o[..., 0] + o[..., 2]) - (s[..., 0] + s[..., 2])) / 2 / sw
    dy = ((o[..., 1] + o[..., 3]) - (s[..., 1] + s[..., 3])) / 2 / sh
    iw = (torch.minimum(s[..., 2], o[..., 2]) - torch.maximum(s[..., 0], o[..., 0])).clamp(min=0)
    ih = (torch.minimum(s[..., 3], o[..., 3]) - torch.maximum(s[..., 1], o[..., 1])).clamp(min=0)
    inter = iw * ih
    union = sw * sh + ow * oh - inter
    return torch.stack([dx, dy, torch.log(ow / sw), torch.log(oh / sh), inter / union, inter / (sw * sh),
                        inter / (ow * oh), (s[..., 1] + s[..., 3]) / 2, (o[..., 1] + o[..., 3]) / 2], -1)


def most_overlapping(boxes: Tensor, box: Tensor, min_iou: float = 0.5) -> int | None:
    """The index of the one of ``boxes`` (N, 4) that overlaps ``box`` (4,) most, if by ``min_iou``: which
    detection a box that came from elsewhere (a label, a grounded box) is."""
    if not len(boxes):
        return None
    overlap = box_iou(boxes, box[None].to(boxes))[:, 0]
    best = int(overlap.argmax())
    return best if float(overlap[best]) >= min_iou else None
