"""Choosing among the beams the first explanation that the detected regions can bear out.

The captioner has not learnt left from right from its regions' box features (docs/captioner.md#runs):
its "A on the left of B" is true about as often as "A on the right of B" would be. The regions it reads
say where each named object is, so of its final beams it says the most probable one whose relation
can hold between detected regions of the two classes it names (scored at least ``min_score``): for
left and right, box centres as the scene graph's relation defines them; for on and under, boxes that
overlap (a box cannot tell which of two overlapping objects is on top). When no beam can, the most
probable one. This is constrained decoding after the fact (cf. Anderson et al. 2017, constrained beam
search); ``model.region_check`` turns it off. ``model.detected_classes_only`` constrains the search itself:
its sentences name only classes the detector found, so that no beam is spent on an object the robot did
not see.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import torch
from torch import Tensor
from torchvision.ops import box_iou

from hitlgrasp.language.checker import DescriptionError, parse_description
from hitlgrasp.language.words import words
from hitlgrasp.models.captioner.model import Caption, Captioner, pad_regions
from hitlgrasp.models.region_detector.model import Regions
from hitlgrasp.structures.scene import CLASSES

if TYPE_CHECKING:
    from hitlgrasp.models.scene_graph.inference import GraphNodes

SAME_OBJECT_IOU = 0.5  # two detections this alike are one object, not a pair
# the relation check's graphs' readings of image i's regions (with their vectors): (i, regions) -> one per graph
GraphReadings = Callable[[int, Regions], "list[GraphNodes]"]


def _holds(relation: str, subject: Tensor, obj: Tensor) -> bool:
    if relation in ("left", "right"):
        subject_x, object_x = (subject[0] + subject[2]) / 2, (obj[0] + obj[2]) / 2
        return bool(subject_x < object_x) if relation == "left" else bool(subject_x > object_x)
    overlap_x = min(subject[2], obj[2]) - max(subject[0], obj[0])
    overlap_y = min(subject[3], obj[3]) - max(subject[1], obj[1])
    return bool(overlap_x > 0 and overlap_y > 0)


@dataclass(frozen=True)
class Backing:
    """The regions a sentence is held to (those scored at least the minimum) and the (subject, object)
    index pairs among them, of the two classes it names and not one object, between which its relation
    can hold."""

    boxes: Tensor
    scores: Tensor
    pairs: list[tuple[int, int]]
    relation: str | None  # None: the sentence is unreadable


def backing(text: str, regions: Regions, min_score: float) -> Backing:
    keep = regions.scores >= min_score
    boxes, scores = regions.boxes[keep].float(), regions.scores[keep].float()
    try:
        parsed = parse_description(text)
    except DescriptionError:
        return Backing(boxes, scores, [], None)
    names = [CLASSES[i] for i in regions.labels[keep].tolist()]
    subjects = [i for i, name in enumerate(names) if name == parsed.subject]
    objects = [i for i, name in enumerate(names) if name == parsed.object]
    if not subjects or not objects:
        return Backing(boxes, scores, [], parsed.relation)
    overlap = box_iou(boxes, boxes)
    pairs = [(s, o) for s in subjects for o in objects
             if s != o and overlap[s, o] <= SAME_OBJECT_IOU and _holds(parsed.relation, boxes[s], boxes[o])]
    return Backing(boxes, scores, pairs, parsed.relation)


def support(text: str, regions: Regions, min_score: float) -> float:
    """How strongly the detected regions bear the sentence out: the best product of the two detection
    scores over its :func:`backing` pairs; 0 when there is none or the sentence is unreadable."""
    found = backing(text, regions, min_score)
    return max((float(found.scores[s] * found.scores[o]) for s, o in found.pairs), default=0.0)


def borne_out(text: str, regions: Regions, min_score: float) -> bool:
    """Whether the sentence's relation can hold between two detected regions of the classes it names."""
    return support(text, regions, min_score) > 0


def choose(beams: list[Caption], regions: Regions, min_score: float, support_weight: float = 0.0) -> Caption:
    """Of the beams that the regions bear out, the one with the highest log-probability plus
    ``support_weight`` times the log of its :func:`support` (0: the most probable); when none is, the most
    probable beam."""
    best, best_value = beams[0], float("-inf")
    for beam in beams:
        backing = support(beam.text, regions, min_score)
        if backing > 0:
            value = beam.log_probability + support_weight * math.log(backing)
            if value > best_value:
                best, best_value = beam, value
    return best


def detected_words(vocabulary: tuple[str, ...], regions: Regions, min_score: float) -> Tensor:
    """(vocabulary,) False for the words of every class name that no region scored at least ``min_score``
    holds, unless a found class's name has them too (True everywhere when no region is found: then there is
    nothing to hold the sentence to)."""
    allowed = torch.ones(len(vocabulary), dtype=torch.bool)
    found = {CLASSES[i] for i in regions.labels[regions.scores >= min_score].tolist()}
    if not found:
        return allowed
    kept = {w for name in found for w in words(name)}
    banned = {w for name in set(CLASSES) - found for w in words(name)} - kept
    for i, word in enumerate(vocabulary):
        allowed[i] = word not in banned
    return allowed


def every_reading(regions: Regions) -> Regions:
    """One row per box and class the detector scores it as (its ``class_scores``), so that a box it named
    wrongly can still bear out a sentence about what it is; the regions as they are without class scores."""
    if regions.class_scores is None:
        return regions
    rows, classes = (regions.class_scores > 0).nonzero(as_tuple=True)
    return Regions(regions.boxes[rows], classes, regions.class_scores[rows, classes], regions.features[rows, :0])


def final_beams(model: Captioner, inputs: list[Tensor], detected: list[Regions | None]
                ) -> tuple[list[list[Caption]], list[Regions | None]]:
    """Each image's final beams from its (N_i, input_dim) region inputs, most probable first (naming only
    detected classes when the model says so), and the regions they are held to (each box as every class
    it is scored as, when the model reads them so)."""
    c = model.config
    regions, padding = pad_regions(inputs)
    if c.every_class:
        detected = [None if d is None else every_reading(d) for d in detected]
    allowed = None
    if c.detected_classes_only:
        everything = torch.ones(len(c.vocabulary), dtype=torch.bool)
        allowed = torch.stack([everything if d is None else detected_words(c.vocabulary, d, c.region_min_score)
                               for d in detected])
    return model.beam_candidates(model.encode(regions, padding), padding, allowed=allowed), detected


def explain_batch(model: Captioner, inputs: list[Tensor], detected: list[Regions | None]) -> list[Caption]:
    """Each image's explanation: of its :func:`final_beams`, the one the model's beam ranker rates best when
    it has one (beam_ranker.py), else the one ``choose`` picks; an image without ``detected`` regions gets
    its most probable beam."""
    return [beams[0] for beams in ranked_explanations(model, inputs, detected)]


def ranked_explanations(model: Captioner, inputs: list[Tensor], detected: list[Regions | None],
                        graph_readings: GraphReadings | None = None) -> list[list[Caption]]:
    """Each image's final beams in the order the robot would say them: :func:`explain_batch`'s explanation first
    (the beam ranker's order, or ``choose``'s pick before the rest by probability), then, when the model has a
    relation check, the first of its best whose relation the scene graphs bear out (relation_check.py), so that a
    robot that doubts its first explanation can say its next (pipelines/self_check.py). ``graph_readings``: the
    check's graphs' readings of image i's regions, where a caller already keeps them (the pipelines share them
    with the self-check and the asking robot); default: read here."""
    from hitlgrasp.models.captioner.beam_ranker import ranked  # they read this module's backing
    from hitlgrasp.models.captioner.relation_check import check_relations, graph_models, read_graphs

    c = model.config
    as_detected = detected  # with their vectors, which a relation check's graphs read
    beams, detected = final_beams(model, inputs, detected)

    def in_order(b: list[Caption], d: Regions | None) -> list[Caption]:
        if d is None or not c.region_check:
            return b
        if c.beam_ranker is not None:
            return ranked(b, d, c.region_min_score, c.beam_ranker)
        first = choose(b, d, c.region_min_score, c.support_weight)
        return [first] + [beam for beam in b if beam is not first]

    ordered = [readable_first(in_order(b, d)) for b, d in zip(beams, detected)]
    check = c.relation_check
    if check is None or not c.region_check:
        return ordered
    if graph_readings is None:
        models = graph_models(check, c.detector_sha256)

        def graph_readings(_: int, regions: Regions) -> list[GraphNodes]:
            return read_graphs(check, models, regions)

    return [b if d is None else check_relations(b, read, graph_readings(i, d), check, c.region_min_score)
            for i, (b, read, d) in enumerate(zip(ordered, detected, as_detected))]


def readable_first(beams: list[Caption]) -> list[Caption]:
    """The beams the sentence checker can read, then the rest, each in its order: on images unlike the training
    scenes the ranker may put "" or "sitting on notebook" first, and a robot should not say that while it has a
    sentence a person can read (on the generated splits the first beam is always readable, so nothing changes)."""
    flags = [readable(beam.text) for beam in beams]
    return [b for b, ok in zip(beams, flags) if ok] + [b for b, ok in zip(beams, flags) if not ok]


def readable(text: str) -> bool:
    """Whether the sentence checker can read ``text`` as a description."""
    try:
        parse_description(text)
    except DescriptionError:
        return False
    return True
