"""What the grounded object looks like as a whole, and where each grasp lies on it.

Which part of an object is graspable depends on what the object is (a watch is held by its face,
a wrench by its shaft, a notebook at the middle of a rim), and a grasp's own pooled square only
sees the few pixels around it. K-GPN therefore also pools the whole box k once per image into an
embedding, and gives every region of interest that embedding with its position inside k.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn
from torchvision.ops import roi_align

from hitlgrasp.structures.scene import CLASSES

UNKNOWN_CLASS = len(CLASSES)  # the class input of an image whose object nobody named
GEOMETRY = 4  # region centre (x, y) in k's frame, region width and height over k's


def position_in_box(boxes: Tensor, k: Tensor) -> Tensor:
    """(N, 4): each box's centre in k's unit frame and its size over k's, clamped to a sane range."""
    size = (k[2:] - k[:2]).clamp(min=1.0)
    centre = ((boxes[:, :2] + boxes[:, 2:]) / 2 - k[:2]) / size
    extent = (boxes[:, 2:] - boxes[:, :2]) / size
    return torch.cat([centre, extent], dim=1).clamp(-1.0, 2.0)


class ObjectContext(nn.Module):
    """Per region: [its own C5 vector | k's embedding | its position in k], mixed back to C5's width."""

    def __init__(self, in_channels: int, roi_size: int, region_dim: int, dim: int, stride: int,
                 classes: int = 0, layers: int = 1, class_input: bool = False):
        super().__init__()
        self.roi_size, self.scale = roi_size, 1.0 / stride
        self.encode = nn.Sequential(nn.Flatten(), nn.Linear(in_channels * roi_size * roi_size, dim),
                                    nn.ReLU(inplace=True))
        # more than one layer lets "where on k" and "what k is" combine before the heads read them
        mixing: list[nn.Module] = [nn.Linear(region_dim + dim + GEOMETRY, region_dim), nn.ReLU(inplace=True)]
        for _ in range(layers - 1):
            mixing += [nn.Linear(region_dim, region_dim), nn.ReLU(inplace=True)]
        self.mix = nn.Sequential(*mixing)
        self.dim = dim
        # training only: name k's class from its embedding, so that the embedding learns what the object is
        self.classify = nn.Linear(dim, classes) if classes else None
        # what k is, when the pipeline knows it (a notebook too wide to hold whole is pinched at a rim, a box is
        # grasped across): zero at the start, so training on from a file without it starts from that file
        self.class_embedding = nn.Embedding(UNKNOWN_CLASS + 1, dim) if class_input else None
        if self.class_embedding is not None:
            nn.init.zeros_(self.class_embedding.weight)

    def embed(self, fmap: Tensor, k_boxes: list[Tensor | None], k_classes: list[int | None] | None = None) -> Tensor:
        """(B, dim) embedding of each image's k (plus its class's, with the class input; None: unknown); an
        image without k gets zeros."""
        given = [i for i, k in enumerate(k_boxes) if k is not None]
        embedding = fmap.new_zeros(len(k_boxes), self.dim)
        if given:
            ks = [k_boxes[i].to(fmap).view(1, 4) for i in given]
            pooled = roi_align(fmap[given], ks, self.roi_size, spatial_scale=self.scale, sampling_ratio=1,
                               aligned=True)
            embedding = embedding.index_copy(0, torch.tensor(given, device=fmap.device), self.encode(pooled))
        if self.class_embedding is not None:
            classes = k_classes or [None] * len(k_boxes)
            index = torch.tensor([UNKNOWN_CLASS if c is None else int(c) for c in classes], device=fmap.device)
            has_k = torch.tensor([k is not None for k in k_boxes], device=fmap.device, dtype=fmap.dtype)
            embedding = embedding + self.class_embedding(index) * has_k[:, None]
        return embedding

    def class_loss(self, fmap: Tensor, k_boxes: list[Tensor | None], k_classes: list[Tensor | None]) -> Tensor:
        """Cross entropy of k's class over the images that have both k and its class."""
        known = [i for i, (k, c) in enumerate(zip(k_boxes, k_classes)) if k is not None and c is not None]
        if self.classify is None:
            return fmap.sum() * 0.0
        if not known:  # still touch the classifier: DistributedDataParallel wants every parameter used
            return self.classify(fmap.new_zeros(1, self.dim)).sum() * 0.0
        logits = self.classify(self.embed(fmap[known], [k_boxes[i] for i in known]))
        return F.cross_entropy(logits, torch.stack([k_classes[i] for i in known]).to(fmap.device))

    def forward(self, fmap: Tensor, regions: Tensor, boxes: list[Tensor], k_boxes: list[Tensor | None],
                k_classes: list[int | None] | None = None) -> Tensor:
        """``regions``: C5 vectors of all images' ``boxes`` in order."""
        embedding = self.embed(fmap, k_boxes, k_classes)
        per_region, geometry = [], []
        for i, (b, k) in enumerate(zip(boxes, k_boxes)):
            per_region.append(embedding[i].expand(len(b), -1))
            geometry.append(position_in_box(b, k.to(b)) if k is not None else b.new_zeros(len(b), GEOMETRY))
        return self.mix(torch.cat([regions, torch.cat(per_region), torch.cat(geometry)], dim=1))
