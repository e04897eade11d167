"""A training-only dense class loss: a 1x1 convolution per stride names each feature cell's class.

Dense labels from a generated root's segmentation maps teach a visual encoder trained from scratch what
each object is far faster than one named box per sentence or region does; the grounding model and the
region detector both use it, and neither needs the head at inference.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from hitlgrasp.structures.scene import CLASSES


def dense_class_heads(channels: dict[int, int]) -> nn.ModuleDict:
    """One 1x1 convolution per stride, from that stride's channels to the classes and "no object"."""
    return nn.ModuleDict({str(s): nn.Conv2d(c, len(CLASSES) + 1, 1) for s, c in sorted(channels.items())})


def dense_class_loss(heads: nn.ModuleDict, feats: dict[int, Tensor], class_maps: Tensor) -> Tensor:
    """Mean over strides of the cross entropy of every cell's class (class id + 1, 0 none), read at the
    cell's centre pixel of ``class_maps`` (B, H, W). Cells whose centre falls outside the map (the padding
    a detector adds to reach a multiple of its stride) are left out."""
    losses = []
    height, width = class_maps.shape[1:]
    for key, head in heads.items():
        stride = int(key)
        logits = head(feats[stride])
        h, w = logits.shape[2:]
        rows = torch.arange(h, device=logits.device) * stride + stride // 2
        cols = torch.arange(w, device=logits.device) * stride + stride // 2
        labels = torch.full((class_maps.shape[0], h, w), -100, dtype=torch.long, device=logits.device)
        inside_rows, inside_cols = rows < height, cols < width
        labels[:, inside_rows.nonzero().squeeze(1)[:, None], inside_cols.nonzero().squeeze(1)] = \
            class_maps[:, rows[inside_rows]][:, :, cols[inside_cols]]
        losses.append(F.cross_entropy(logits, labels, ignore_index=-100))
    return torch.stack(losses).mean()
