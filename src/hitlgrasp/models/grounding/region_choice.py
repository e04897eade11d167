"""Choosing the grounded box among the region detector's regions, by what the sentence names.

Most of the one-stage model's errors are a box on the wrong object (docs/grounding.md): its visual
encoder is a frozen copy of the region detector's, and does not know every class by sight. The region
detector's crop classifier names each region from its own pixels, and the text encoder's sentence
vector says which classes the sentence names (a probe reads the subject's class from the frozen MiniLM
vector for 96% of val sentences). So the model's answer may be re-read against the regions: each
region r is scored

    mass(r)^(1 - a - b) * subject(r)^a * pair(r)^b

where ``mass`` is the grounding model's probability on anchors whose box has IoU >= 0.5 with r,
``subject`` the sentence's subject-class distribution dotted with r's class scores, and ``pair`` the best
partner region for the sentence's object class and relation (left and right by box centres, on and
under by overlap, as the captioner's region check reads them). The sentence's classes and relation come
from :class:`SentenceParts`, a small head on the frozen sentence vector, trained on the training
sentences (``train.stage "region_choice"``), which also chooses a, b and the "not found" rule on val.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import Tensor, nn
from torchvision.ops import box_iou

from hitlgrasp.data.scene_graph import RELATIONS
from hitlgrasp.models.grounding.config import RegionChoiceConfig
from hitlgrasp.models.region_detector.model import Regions
from hitlgrasp.structures.scene import CLASSES

SAME_OBJECT_IOU = 0.5  # two regions this alike are one object, not a pair
FLOOR = 1e-6  # keeps a zero factor from erasing the others' order


@dataclass(frozen=True)
class RegionTable:
    """One image's detected regions in the grounding model's input pixels: ``boxes`` (R, 4), one row per
    distinct box, and ``classes`` (R, C) the detector's score of each box for each class (0 where it
    offered the box as none of them)."""

    boxes: Tensor
    classes: Tensor

    @classmethod
    def from_regions(cls, regions: Regions, scale_x: float = 1.0, scale_y: float = 1.0,
                     every_class: bool = False) -> RegionTable:
        """The detector offers one box as several classes (its crop classifier's, its box head's): one row.
        With ``every_class`` (and a detector that gives ``class_scores``), each row holds the detector's
        score of that box for every class, so that a box it named wrongly can still be the subject."""
        if len(regions.boxes) == 0:
            return cls(torch.zeros(0, 4), torch.zeros(0, len(CLASSES)))
        boxes = regions.boxes.float()
        unique, row = torch.unique(boxes, dim=0, return_inverse=True)
        classes = torch.zeros(len(unique), len(CLASSES))
        if every_class and regions.class_scores is not None:
            index = row[:, None].expand(-1, len(CLASSES))
            classes.scatter_reduce_(0, index, regions.class_scores.float(), reduce="amax")
        scores = regions.scores.float()
        flat = row * len(CLASSES) + regions.labels.long()
        classes.view(-1).scatter_reduce_(0, flat, scores, reduce="amax")
        return cls(unique * unique.new_tensor([scale_x, scale_y, scale_x, scale_y]), classes)


@dataclass(frozen=True)
class SentenceReading:
    """Per sentence: the probability of each class being its subject and its object, and of each relation."""

    subject: Tensor  # (N, C)
    object: Tensor  # (N, C)
    relation: Tensor  # (N, len(RELATIONS))


class SentenceParts(nn.Module):
    """What a sentence names, read from its frozen sentence vector: subject class, object class, relation."""

    def __init__(self, in_dim: int, hidden: int):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(in_dim, hidden), nn.ReLU(inplace=True),
                                 nn.Linear(hidden, 2 * len(CLASSES) + len(RELATIONS)))

    def _logits(self, vectors: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        out = self.net(vectors)
        c = len(CLASSES)
        return out[:, :c], out[:, c:2 * c], out[:, 2 * c:]

    def forward(self, vectors: Tensor) -> SentenceReading:
        subject, obj, relation = self._logits(vectors)
        return SentenceReading(subject.softmax(1), obj.softmax(1), relation.softmax(1))

    def loss(self, vectors: Tensor, subject: Tensor, obj: Tensor, relation: Tensor) -> Tensor:
        """Cross entropy of the three readings (class ids into CLASSES, relation ids into RELATIONS)."""
        logits = self._logits(vectors)
        return sum(F.cross_entropy(out, target, label_smoothing=0.05)
                   for out, target in zip(logits, (subject, obj, relation)))


def relation_fits(boxes: Tensor) -> Tensor:
    """(R, R, len(RELATIONS)): 1 where relation k can hold with region i the subject and region j the object."""
    centre = (boxes[:, 0] + boxes[:, 2]) / 2
    low = torch.maximum(boxes[:, None, :2], boxes[None, :, :2])
    high = torch.minimum(boxes[:, None, 2:], boxes[None, :, 2:])
    overlap = (high > low).all(2).float()
    left = (centre[:, None] < centre[None, :]).float()
    by_relation = {"on": overlap, "under": overlap, "left": left, "right": 1 - left}
    fits = torch.stack([by_relation[r] for r in RELATIONS], 2)
    return fits * (box_iou(boxes, boxes) <= SAME_OBJECT_IOU).float()[:, :, None]


@dataclass(frozen=True)
class RegionScores:
    """Per sentence and region: the three factors of the region's score."""

    mass: Tensor  # (N, R)
    subject: Tensor  # (N, R)
    pair: Tensor  # (N, R)

    def combined(self, subject_weight: float, pair_weight: float) -> Tensor:
        rest = 1.0 - subject_weight - pair_weight
        return (self.mass.clamp(min=FLOOR) ** rest * self.subject.clamp(min=FLOOR) ** subject_weight
                * self.pair.clamp(min=FLOOR) ** pair_weight)

    def choose(self, subject_weight: float, pair_weight: float, min_mass: float,
               valid: Tensor | None = None) -> tuple[Tensor, Tensor]:
        """Per sentence, the best-scoring region (among the ``valid`` ones, where given; at least one region
        each) and whether it holds enough of the model's mass to stand; where not, the model's own box does."""
        combined = self.combined(subject_weight, pair_weight)
        if valid is not None:
            combined = combined.masked_fill(~valid, -1.0)
        pick = combined.argmax(1)
        trusted = self.mass[torch.arange(len(pick)), pick] >= min_mass
        return pick, trusted if valid is None else trusted & valid.any(1)


def region_scores(anchor_probs: Tensor, anchor_boxes: Tensor, reading: SentenceReading, table: RegionTable,
                  iou: float = 0.5) -> RegionScores:
    """The factors for N sentences about one image: ``anchor_probs`` (N, T) the model's probability of each
    anchor, ``anchor_boxes`` (N, T, 4) each anchor's decoded box for that sentence."""
    n, r = len(anchor_probs), len(table.boxes)
    if r == 0:
        empty = anchor_probs.new_zeros(n, 0)
        return RegionScores(empty, empty, empty)
    overlap = torch.stack([box_iou(boxes, table.boxes) >= iou for boxes in anchor_boxes]).float()  # (N, T, R)
    mass = (anchor_probs[:, :, None] * overlap).sum(1)
    subject = reading.subject @ table.classes.T
    partner = reading.object @ table.classes.T  # (N, R)
    fits = torch.einsum("ijk,nk->nij", relation_fits(table.boxes), reading.relation)  # (N, R, R)
    pair = (fits * partner[:, None, :]).amax(2)
    return RegionScores(mass, subject, pair)


def voted_with_own(chosen: Tensor, own: Tensor, weight: float, min_iou: float) -> Tensor:
    """(N, 4): each chosen region's box moved ``weight`` of the way to the model's own box for that sentence,
    where the two overlap with IoU at least ``min_iou`` (they then mark one object's edges twice)."""
    if weight == 0 or not len(chosen):
        return chosen
    agree = box_iou(chosen, own).diagonal() >= min_iou
    return torch.where(agree[:, None], (1 - weight) * chosen + weight * own, chosen)


def found_score(absent_prob: Tensor, scores: RegionScores, weight: float) -> Tensor:
    """(1 - p(not in the scene))^(1 - w) * (the best region's subject score)^w, per sentence: a sentence
    about a class that no region shows is less likely to be about anything here."""
    best = scores.subject.amax(1) if scores.subject.shape[1] else absent_prob.new_zeros(len(absent_prob))
    return (1 - absent_prob).clamp(min=FLOOR) ** (1 - weight) * best.clamp(min=FLOOR) ** weight


class RegionReader:
    """The region detector that a region choice reads: an image at the grounding model's input size to its
    region table (``every_class``: :meth:`RegionTable.from_regions`)."""

    def __init__(self, detector: nn.Module, every_class: bool = False):
        self.detector, self.every_class = detector.eval(), every_class

    @classmethod
    def load(cls, choice: RegionChoiceConfig) -> RegionReader:
        """The choice's detector; ValueError when it is not the one the choice was made with."""
        from hitlgrasp.models.region_detector.cache import load_matching_detector

        return cls(load_matching_detector(choice.detector, choice.detector_sha256)[0], choice.every_class)

    @torch.no_grad()
    def table(self, image: Tensor) -> RegionTable:
        """``image`` (3, H, W) in [0, 1], resized to the detector's input when it differs."""
        c = self.detector.config
        height, width = image.shape[-2:]
        if (height, width) != (c.height, c.width):
            image = F.interpolate(image[None], (c.height, c.width), mode="bilinear", align_corners=False)[0]
        regions = self.detector.detect(image[None])[0]
        return RegionTable.from_regions(regions, width / c.width, height / c.height, self.every_class)


@dataclass(frozen=True)
class Evidence:
    """One val sentence as the weight search sees it: its region factors (R,) and which regions fit its
    subject, whether the model's own box does, p(not in the scene), and whether it has a subject here."""

    mass: Tensor
    subject: Tensor
    pair: Tensor
    region_correct: Tensor
    own_correct: bool
    absent_prob: float
    present: bool
    style: str = ""  # the sentence's phrasing, for the 5% rule per phrasing
    image: int | None = None  # which val image it was asked about, for the rule's standard error


def evidence_rows(scores: RegionScores, region_correct: Tensor, own_correct: list[bool], absent: Tensor,
                  present: list[bool], styles: list[str] | None = None, image: int | None = None
                  ) -> list[Evidence]:
    """Split one image's factors (N, R) into one :class:`Evidence` per sentence; ``region_correct`` (N, R)."""
    styles = styles or [""] * len(present)
    return [Evidence(scores.mass[n], scores.subject[n], scores.pair[n], region_correct[n], own_correct[n],
                     float(absent[n]), present[n], styles[n], image) for n in range(len(present))]


@dataclass(frozen=True)
class StackedEvidence:
    """Val sentences' :class:`Evidence`, padded to one width (``valid`` marks real regions), so that each
    candidate weighting is scored in one pass."""

    mass: Tensor  # (N, R)
    subject: Tensor
    pair: Tensor
    region_correct: Tensor  # (N, R) bool
    valid: Tensor  # (N, R) bool
    own_correct: Tensor  # (N,) bool
    absent_prob: Tensor  # (N,)
    present: Tensor  # (N,) bool

    @classmethod
    def of(cls, items: list[Evidence]) -> StackedEvidence:
        width = max((len(item.mass) for item in items), default=0)

        def padded(name: str) -> Tensor:
            rows = [F.pad(getattr(item, name).float(), (0, width - len(item.mass))) for item in items]
            return torch.stack(rows) if rows else torch.zeros(0, width)

        valid = torch.stack([torch.arange(width) < len(item.mass) for item in items]) if items else \
            torch.zeros(0, width, dtype=torch.bool)
        return cls(padded("mass"), padded("subject"), padded("pair"), padded("region_correct") > 0, valid,
                   torch.tensor([item.own_correct for item in items], dtype=torch.bool),
                   torch.tensor([item.absent_prob for item in items]),
                   torch.tensor([item.present for item in items], dtype=torch.bool))

    def correct(self, subject_weight: float, pair_weight: float, min_mass: float) -> Tensor:
        """(N,) whether the box chosen with these weights fits the sentence's subject (False when absent)."""
        if self.mass.shape[1] == 0:
            return self.own_correct & self.present
        scores = RegionScores(self.mass, self.subject, self.pair)
        pick, trusted = scores.choose(subject_weight, pair_weight, min_mass, self.valid)
        fits = self.region_correct[torch.arange(len(pick)), pick]
        return torch.where(trusted, fits, self.own_correct) & self.present

    def product_found(self, weight: float) -> Tensor:
        """:func:`found_score` of every sentence (padding has subject score 0, so it changes no maximum)."""
        return found_score(self.absent_prob, RegionScores(self.mass, self.subject, self.pair), weight)


WEIGHT_GRID = (0.0, 0.2, 0.35, 0.5, 0.6, 0.7)
PAIR_GRID = (0.0, 0.1, 0.2, 0.3)
FOUND_GRID = (0.0, 0.15, 0.3, 0.5, 0.7, 1.0)


def choose_weights(items: list[Evidence], min_mass: float) -> dict[str, float]:
    """The subject and pair weights that ground the most val sentences right (ties: the smaller weights),
    then the found weight and threshold that maximise acc@0.5 plus absent sentences rejected, rejecting at
    most 5% of each phrasing's true ones (``choose_threshold``). Returns them with the metrics they give."""
    from hitlgrasp.evaluation.grounding_eval import Outcome, choose_threshold, grounding_metrics

    stacked = StackedEvidence.of(items)
    pairs = [(a, b) for a in WEIGHT_GRID for b in PAIR_GRID if a + b < 1]
    accuracy = {ab: stacked.correct(*ab, min_mass) for ab in pairs}
    subject_weight, pair_weight = max(pairs, key=lambda ab: (int(accuracy[ab].sum()), -sum(ab)))
    correct = accuracy[(subject_weight, pair_weight)].tolist()
    present = stacked.present.tolist()
    best: dict[str, float] = {}
    for weight in FOUND_GRID:
        scores = stacked.product_found(weight).tolist()
        outcomes = [Outcome(p, score, ok, item.style, item.image)
                    for p, score, ok, item in zip(present, scores, correct, items)]
        threshold = choose_threshold(outcomes)
        m = grounding_metrics(outcomes, threshold)
        value = m["acc@0.5"] + (m["rejected_absent"] if m["n_absent"] else 0.0)
        if not best or value > best["value"]:
            best = {"value": value, "found_weight": weight, "threshold": threshold, "acc@0.5": m["acc@0.5"],
                    "rejected_absent": m["rejected_absent"], "rejected_present": m["rejected_present"]}
    return {"subject_weight": subject_weight, "pair_weight": pair_weight} | {k: v for k, v in best.items()
                                                                           if k != "value"}
