"""Choosing among the beams the first explanation that the detected regions can bear out.

The captioner has not learnt left from right from its regions' box features (docs/captioner.md#runs):
its "A on the left of B" is true about as often as "A on the right of B" would be. The regions it reads
say where each named object is, so of its final beams it says the most probable one whose relation
can hold between detected regions of the two classes it names (scored at least ``min_score``): for
left and right, box centres as the scene graph's relation defines them; for on and under, boxes that
overlap (a box cannot tell which of two overlapping objects is on top). When no beam can, the most
probable one. This is constrained decoding after the fact (cf. Anderson et al. 2017, constrained beam
search); ``model.region_check`` turns it off.
"""

from __future__ import annotations

from torch import Tensor
from torchvision.ops import box_iou

from hitlgrasp.language.checker import DescriptionError, parse_description
from hitlgrasp.models.captioner.model import Caption
from hitlgrasp.models.region_detector.model import Regions
from hitlgrasp.structures.scene import CLASSES

SAME_OBJECT_IOU = 0.5  # two detections this alike are one object, not a pair


def _holds(relation: str, subject: Tensor, obj: Tensor) -> bool:
    if relation in ("left", "right"):
        subject_x, object_x = (subject[0] + subject[2]) / 2, (obj[0] + obj[2]) / 2
        return bool(subject_x < object_x) if relation == "left" else bool(subject_x > object_x)
    overlap_x = min(subject[2], obj[2]) - max(subject[0], obj[0])
    overlap_y = min(subject[3], obj[3]) - max(subject[1], obj[1])
    return bool(overlap_x > 0 and overlap_y > 0)


def borne_out(text: str, regions: Regions, min_score: float) -> bool:
    """Whether the sentence's relation can hold between two detected regions of the classes it names."""
    try:
        parsed = parse_description(text)
    except DescriptionError:
        return False
    keep = regions.scores >= min_score
    boxes, names = regions.boxes[keep].float(), [CLASSES[i] for i in regions.labels[keep].tolist()]
    subjects = [i for i, name in enumerate(names) if name == parsed.subject]
    objects = [i for i, name in enumerate(names) if name == parsed.object]
    if not subjects or not objects:
        return False
    overlap = box_iou(boxes, boxes)
    return any(_holds(parsed.relation, boxes[s], boxes[o]) for s in subjects for o in objects
               if s != o and overlap[s, o] <= SAME_OBJECT_IOU)


def choose(beams: list[Caption], regions: Regions, min_score: float) -> Caption:
    """The most probable beam that the regions bear out, else the most probable beam."""
    return next((beam for beam in beams if borne_out(beam.text, regions, min_score)), beams[0])
