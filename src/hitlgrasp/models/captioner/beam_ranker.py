"""A learnt choice among the captioner's final beams (beyond the paper).

The region check's rule says the most probable beam that the detected regions bear out, weighed by the two
named detections' scores. Some beam is right far more often than that beam is (docs/captioner.md), so a
logistic regression, fitted on training images' beams to predict whether the sentence checker finds a beam
right (the committed one: right, with a subject on whose true box K-GPN's top grasp is right,
`benchmarks/beam_ranker.py --label grasped`), reads what the robot itself sees of each beam: its
log-probability and rank, whether it is readable and borne out, its relation, how many region pairs bear it
out, and the best pair's detection scores, relative position, overlap and sizes, how near the subject's box
comes to the image's edge (an object partly out of view is one the robot may not be able to grasp), and the
subject's class. The robot says the beam with the highest predicted chance.
``benchmarks/beam_ranker.py`` fits it and chooses its regularisation on val.
"""

from __future__ import annotations

import math

import torch
from torchvision.ops import box_iou

from hitlgrasp.evaluation.logistic import fit_logistic
from hitlgrasp.language.checker import DescriptionError, parse_description
from hitlgrasp.models.captioner.config import BeamRanker
from hitlgrasp.models.captioner.model import Caption
from hitlgrasp.models.captioner.region_check import backing
from hitlgrasp.models.region_detector.model import Regions
from hitlgrasp.structures.scene import CLASSES

RELATIONS = ("left", "right", "on", "under")


def beam_features(beam: Caption, rank: int, top: float, regions: Regions, min_score: float, width: int,
                  height: int) -> list[float]:
    """The BEAM_FEATURES numbers the ranker reads of one beam (``top``: the most probable beam's
    log-probability; boxes in the ``width`` x ``height`` detector input)."""
    found = backing(beam.text, regions, min_score)
    classes = subject_class(beam.text)
    same = float(names_one_class_twice(beam.text))
    values = [beam.log_probability, beam.log_probability - top, float(rank == 0), float(found.relation is not None),
              float(bool(found.pairs)), *(float(found.relation == r) for r in RELATIONS), math.log1p(len(found.pairs))]
    if not found.pairs:
        return values + [0.0] * 12 + classes + [same, 0.0, 0.0, 0.0]
    s, o = max(found.pairs, key=lambda pair: float(found.scores[pair[0]] * found.scores[pair[1]]))
    subject, obj = found.boxes[s], found.boxes[o]
    dx = float((subject[0] + subject[2] - obj[0] - obj[2]) / 2 / width)
    dy = float((subject[1] + subject[3] - obj[1] - obj[3]) / 2 / height)
    area = width * height
    overlaps = int((box_iou(found.boxes, subject[None])[:, 0] > 0.05).sum()) - 1
    return values + [math.log(float(found.scores[s])), math.log(float(found.scores[o])), abs(dx), dy,
                     float(box_iou(subject[None], obj[None])[0, 0]),
                     math.log(float((subject[2] - subject[0]) * (subject[3] - subject[1])) / area + 1e-4),
                     math.log(float((obj[2] - obj[0]) * (obj[3] - obj[1])) / area + 1e-4), math.log1p(overlaps),
                     abs(dx) * float(found.relation in ("left", "right")),
                     dy * float(found.relation in ("on", "under")), *border_features(subject, width, height),
                     *classes, *pair_shape(subject, obj, found.relation, same)]


def names_one_class_twice(text: str) -> bool:
    """Whether the sentence's subject and object are of one class ("box on box"): the robot says so mostly
    about one object that the detector offered twice, or about a second object of the class it made up."""
    try:
        parsed = parse_description(text)
    except DescriptionError:
        return False
    return parsed.subject == parsed.object


def pair_shape(subject: torch.Tensor, obj: torch.Tensor, relation: str | None, same: float) -> list[float]:
    """The share of the smaller box that lies inside the other, once where the sentence says "left" or
    "right" (a small object resting on a big one has a centre left or right of the big one's centre too) and
    once where it says "on" or "under"; and that share where the sentence names one class twice (one
    object's box and a part of it)."""
    low, high = torch.maximum(subject[:2], obj[:2]), torch.minimum(subject[2:], obj[2:])
    inside = float((high - low).clamp(min=0).prod())
    smaller = min(float((b[2:] - b[:2]).clamp(min=1.0).prod()) for b in (subject, obj))
    share = inside / smaller
    return [same, share * float(relation in ("left", "right")), share * float(relation in ("on", "under")),
            share * same]


def subject_class(text: str) -> list[float]:
    """One-hot of the sentence's subject class (all 0 when it cannot be read)."""
    onehot = [0.0] * len(CLASSES)
    try:
        onehot[CLASSES.index(parse_description(text).subject)] = 1.0
    except DescriptionError:
        pass
    return onehot


def border_features(box: torch.Tensor, width: int, height: int) -> list[float]:
    """Whether a box touches the image's edge (within 2 pixels), and the log of its distance to it in pixels."""
    x1, y1, x2, y2 = (float(v) for v in box)
    edge = max(0.0, min(x1, y1, width - x2, height - y2))
    return [float(edge <= 2.0), math.log1p(edge)]


def all_features(beams: list[Caption], regions: Regions, min_score: float, width: int, height: int
                 ) -> list[list[float]]:
    top = beams[0].log_probability
    return [beam_features(b, k, top, regions, min_score, width, height) for k, b in enumerate(beams)]


def best_index(ranker: BeamRanker, features: list[list[float]]) -> int:
    """Which of the beams (their :func:`all_features`) the ranker gives the highest chance of being right;
    the first of equals."""
    return ranker_order(ranker, features)[0]


def ranker_order(ranker: BeamRanker, features: list[list[float]]) -> list[int]:
    """The beams' indices, the ranker's likeliest right first (of equals, the earlier beam first)."""
    scores = [ranker.score(f) for f in features]
    return sorted(range(len(scores)), key=lambda k: (-scores[k], k))


def rank(beams: list[Caption], regions: Regions, min_score: float, ranker: BeamRanker) -> Caption:
    """The beam the ranker gives the highest chance of being right (the first of equals)."""
    return ranked(beams, regions, min_score, ranker)[0]


def ranked(beams: list[Caption], regions: Regions, min_score: float, ranker: BeamRanker) -> list[Caption]:
    """Every beam, the ranker's likeliest right first (of equals, the more probable beam first): :func:`rank`'s
    choice, then what the robot would say instead."""
    return [beams[k] for k in ranker_order(ranker, all_features(beams, regions, min_score, ranker.width,
                                                                  ranker.height))]


def fit(features: torch.Tensor, right: torch.Tensor, decay: float, width: int, height: int) -> BeamRanker:
    """An L2-regularised logistic regression (L-BFGS) on standardised ``features`` (B, BEAM_FEATURES)."""
    # a floor on the scale: a class that is rarely a subject in training must not blow up on a new image
    mean, scale = features.mean(0), features.std(0).clamp_min(0.01)
    w = fit_logistic((features - mean) / scale, right, decay)
    return BeamRanker(width=width, height=height, mean=mean.tolist(), scale=scale.tolist(), weights=w.tolist())
