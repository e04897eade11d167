"""The occlusion reader: for two touching regions, which lies on the other, from their pixels (and depth).

The scene graph starts its edges from the two regions' detector vectors and their boxes' geometry, without the
pixels where the boxes meet (a departure from IMP, docs/scene_graph.md), and it misses objects that lie plainly on
another: a red toothbrush across a blue tube of toothpaste. Who lies on whom shows where the boxes overlap. This CNN
reads a square crop of the pair's union box with one mask channel per box (the dual spatial masks of relationship
detectors, Dai et al. 2017), optionally the depth map's heights, and the boxes' relative geometry. It is the asking
robot's most direct question ("does something lie on the object I am about to pick?", docs/table1.md, forty-sixth
session); no pipeline reads it yet, and no weights are committed.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor, nn

from hitlgrasp.models.box_geometry import PAIR_GEOMETRY, relative_geometry
from hitlgrasp.models.fast_inference import FastInference
from hitlgrasp.models.occlusion.config import OUTCOMES, OcclusionConfig
from hitlgrasp.models.region_detector.crop_classifier import conv_stage, square_boxes
from hitlgrasp.models.region_detector.model import IMAGE_MEAN, IMAGE_STD
from hitlgrasp.models.threaded_roi_align import roi_align

FIRST_ON_SECOND, SECOND_ON_FIRST = OUTCOMES.index("first on second"), OUTCOMES.index("second on first")


def touching_pairs(boxes: Tensor, touch: float) -> Tensor:
    """(P, 2) index pairs i < j of the boxes (N, 4) that overlap once each is grown by ``touch`` pixels: the only
    pairs where one can lie on the other."""
    if len(boxes) < 2:
        return torch.zeros(0, 2, dtype=torch.long)
    grown = boxes.float() + torch.tensor([-touch, -touch, touch, touch])
    lo = torch.maximum(grown[:, None, :2], grown[None, :, :2])
    hi = torch.minimum(grown[:, None, 2:], grown[None, :, 2:])
    meet = ((hi - lo) > 0).all(-1)
    return torch.nonzero(torch.triu(meet, diagonal=1))


def cell_grid(squares: Tensor, cells: int) -> tuple[Tensor, Tensor]:
    """(P, cells) x and (P, cells) y of the centres of a ``cells`` x ``cells`` grid over each square (P, 4)."""
    steps = (torch.arange(cells, dtype=torch.float32) + 0.5) / cells
    xs = squares[:, :1] + steps * (squares[:, 2:3] - squares[:, :1])
    ys = squares[:, 1:2] + steps * (squares[:, 3:4] - squares[:, 1:2])
    return xs, ys


def box_masks(squares: Tensor, boxes: Tensor, size: int) -> Tensor:
    """(P, size, size) 1 where a crop cell of each square (P, 4) falls inside the matching box (P, 4)."""
    xs, ys = cell_grid(squares, size)
    inside_x = (xs >= boxes[:, :1]) & (xs <= boxes[:, 2:3])
    inside_y = (ys >= boxes[:, 1:2]) & (ys <= boxes[:, 3:4])
    return (inside_y[:, :, None] & inside_x[:, None, :]).float()


@dataclass
class PairReading:
    logits: Tensor  # (P, 3) over OUTCOMES
    owners: Tensor  # (P, 3, c, c) logits of who each cell of the crop shows: neither, the first, the second


class OcclusionNet(nn.Module):
    """Logits over :data:`OUTCOMES` for ordered pairs of boxes in normalised images.

    Its first stages name, for every cell of the crop, which of the two objects it shows (taught by the generated
    instance masks in training); the head reads, beside the pooled features, how much of the overlap of the two
    boxes each object owns (the upper one owns it), how much of each box it shows, and how much the overlap looks
    like each object's own cells."""

    def __init__(self, config: OcclusionConfig):
        super().__init__()
        self.config = config
        stages, inputs = [], 6 if config.depth else 5
        for k, outputs in enumerate(config.channels):
            stages.append(conv_stage(inputs, outputs, 1 if k == 0 else 2))
            inputs = outputs
        split = max(1, len(stages) // 2)
        self.low, self.high = nn.Sequential(*stages[:split]), nn.Sequential(*stages[split:])
        self.owner = nn.Conv2d(config.channels[split - 1], 3, 1)
        self.head = nn.Sequential(nn.Linear(inputs + PAIR_GEOMETRY + 8, config.hidden), nn.ReLU(),
                                  nn.Dropout(config.dropout), nn.Linear(config.hidden, len(OUTCOMES)))
        self.sharpness = nn.Parameter(torch.tensor(10.0))  # of the likeness of a cell to either object
        self._inference_low = FastInference(self.low)  # folded and channels-last in eval mode
        self._inference_high = FastInference(self.high)

    @property
    def owner_cells(self) -> int:
        return self.config.size // 2 ** len(self.low)

    def squares(self, firsts: Tensor, seconds: Tensor) -> Tensor:
        """(P, 4) the square crop around each pair's union box."""
        union = torch.cat([torch.minimum(firsts[:, :2], seconds[:, :2]),
                           torch.maximum(firsts[:, 2:], seconds[:, 2:])], 1)
        return square_boxes(union, self.config.margin)

    def forward(self, images: Tensor, boxes: list[Tensor], pairs: list[Tensor], depths: Tensor | None = None
                ) -> PairReading:
        """``images`` (B, 3, H, W) normalised, ``boxes`` one (N_b, 4) tensor per image in its pixels, ``pairs`` one
        (P_b, 2) tensor of (first, second) indices into that image's boxes; ``depths`` (B, 1, H, W) in millimetres
        for a reader of depth."""
        cells = self.owner_cells
        if sum(len(p) for p in pairs) == 0:
            return PairReading(images.new_zeros(0, len(OUTCOMES)), images.new_zeros(0, 3, cells, cells))
        firsts = torch.cat([b[p[:, 0]] for b, p in zip(boxes, pairs)]).float()
        seconds = torch.cat([b[p[:, 1]] for b, p in zip(boxes, pairs)]).float()
        squares = self.squares(firsts, seconds)
        size = self.config.size
        crops = roi_align(images, list(squares.split([len(p) for p in pairs])), (size, size), spatial_scale=1.0,
                          sampling_ratio=2, aligned=True)
        first_mask, second_mask = box_masks(squares, firsts, cells), box_masks(squares, seconds, cells)
        masks = torch.stack([box_masks(squares, firsts, size), box_masks(squares, seconds, size)], 1)
        inputs = [crops, masks]
        if self.config.depth:
            if depths is None:
                raise ValueError("this occlusion reader reads a depth map, and none was given")
            near = roi_align(depths, list(squares.split([len(p) for p in pairs])), (size, size), spatial_scale=1.0,
                             sampling_ratio=2, aligned=True)
            inputs.append((near.amax((2, 3), keepdim=True) - near) / 50.0)
        low = self._inference_low(torch.cat(inputs, 1))
        owners = self.owner(low)
        shown = torch.softmax(owners, 1)
        overlap = first_mask * second_mask
        area = overlap.sum((1, 2)).clamp(min=1.0)
        owned = [(shown[:, k] * overlap).sum((1, 2)) / area for k in (1, 2)]
        visible = [(shown[:, k] * m).sum((1, 2)) / m.sum((1, 2)).clamp(min=1.0)
                   for k, m in ((1, first_mask), (2, second_mask))]
        pixels = nn.functional.adaptive_avg_pool2d(crops, cells)
        likeness = [share for features in (low, pixels)
                    for share in overlap_likeness(features, first_mask, second_mask, self.sharpness)]
        pooled = self._inference_high(low).mean((2, 3))
        scale = torch.cat([(squares[:, 2:] - squares[:, :2])] * 2, 1)
        corner = squares[:, :2].repeat(1, 2)
        geometry = relative_geometry((firsts - corner) / scale, (seconds - corner) / scale)
        shares = torch.stack(owned + visible + likeness, 1)
        return PairReading(self.head(torch.cat([pooled, geometry, shares], 1)), owners)


def overlap_likeness(features: Tensor, first: Tensor, second: Tensor, sharpness: Tensor) -> tuple[Tensor, Tensor]:
    """How much the cells where the two boxes overlap look like each object: each object's mean feature over the
    cells only its box covers, each overlap cell's cosine likeness to both, a softmax between them, averaged over
    the overlap; (P,) for the first and the second. The upper object continues into the overlap."""
    only_first, only_second, both = first * (1 - second), second * (1 - first), first * second
    unit = nn.functional.normalize(features, dim=1)

    def mean_over(mask: Tensor) -> Tensor:
        return nn.functional.normalize((unit * mask[:, None]).sum((2, 3)) / mask.sum((1, 2)).clamp(min=1.0)[:, None],
                                       dim=1)

    like = torch.stack([(unit * mean_over(m)[:, :, None, None]).sum(1) for m in (only_first, only_second)], 1)
    share = torch.softmax(sharpness * like, 1)
    area = both.sum((1, 2)).clamp(min=1.0)
    return (share[:, 0] * both).sum((1, 2)) / area, (share[:, 1] * both).sum((1, 2)) / area


def owner_targets(segmentation: Tensor, squares: Tensor, first: Tensor, second: Tensor, cells: int) -> Tensor:
    """(P, cells, cells) who each crop cell truly shows, from the instance mask (H, W) of VMRD indices: 1 the first
    object (``first`` (P,) VMRD indices), 2 the second, 0 anything else (the table, a third object, off the
    image)."""
    xs, ys = cell_grid(squares, cells)
    height, width = segmentation.shape
    inside = ((ys >= 0) & (ys < height))[:, :, None] & ((xs >= 0) & (xs < width))[:, None, :]
    rows = ys.long().clamp(0, height - 1)[:, :, None].expand(-1, -1, cells)
    columns = xs.long().clamp(0, width - 1)[:, None, :].expand(-1, cells, -1)
    shown = torch.where(inside, segmentation[rows, columns], torch.zeros_like(rows))
    targets = torch.zeros_like(shown)
    targets[shown == first[:, None, None]] = 1
    targets[shown == second[:, None, None]] = 2
    return targets


def normalise(images: Tensor) -> Tensor:
    """(B, 3, H, W) images in [0, 1] as the network reads them (the region detector's normalisation)."""
    mean = torch.tensor(IMAGE_MEAN).view(1, 3, 1, 1)
    std = torch.tensor(IMAGE_STD).view(1, 3, 1, 1)
    return (images - mean) / std


@torch.no_grad()
def on_probabilities(model: OcclusionNet, image: Tensor, boxes: Tensor, depth: Tensor | None = None) -> Tensor:
    """(N, N) the probability that box i lies on box j, for an image (3, H, W) in [0, 1] and its boxes (N, 4) in
    its pixels; each touching pair read in both orders and the two readings averaged, 0 for boxes that do not
    touch."""
    n = len(boxes)
    on = torch.zeros(n, n)
    pairs = touching_pairs(boxes, model.config.touch)
    if not len(pairs):
        return on
    both = torch.cat([pairs, pairs.flip(1)])
    p = torch.softmax(model(normalise(image[None]), [boxes.float()], [both],
                            None if depth is None else depth[None]).logits, 1)
    forward, backward = p[: len(pairs)], p[len(pairs):]
    i, j = pairs[:, 0], pairs[:, 1]
    on[i, j] = (forward[:, FIRST_ON_SECOND] + backward[:, SECOND_ON_FIRST]) / 2
    on[j, i] = (forward[:, SECOND_ON_FIRST] + backward[:, FIRST_ON_SECOND]) / 2
    return on
