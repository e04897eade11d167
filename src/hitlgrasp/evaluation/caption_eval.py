"""Scores of generated explanations: judged by the sentence checker against the scene, and CIDEr-D.

``accuracy``: the sentence is true in the scene and its subject is collision-free, so the robot's plan
would be right; ``subject_accuracy``: its subject is collision-free, whatever the relation says;
``CIDEr-D``: pycocoevalcap's scorer against the scene's grasp descriptions (robot phrasing).
"""

from __future__ import annotations

from collections.abc import Iterable

from pycocoevalcap.cider.cider import Cider

from hitlgrasp.data.records import SceneRecord
from hitlgrasp.language.checker import DescriptionError, check_description
from hitlgrasp.language.words import words
from hitlgrasp.models.captioner.reward import subject_is_free


def judge(text: str, record: SceneRecord) -> tuple[bool, bool]:
    """(true with a collision-free subject, subject collision-free) for one sentence about one scene."""
    try:
        result = check_description(text, record.scene, record.lvmrd.graph)
    except DescriptionError:
        return False, False
    return result.true and result.subject_collision_free, subject_is_free(text, record.scene, record.lvmrd.graph)


def graspable_right(text: str, record: SceneRecord) -> bool:
    """True in the scene for some subject that is collision-free and has labelled grasps: an explanation the
    robot can act on (the checker's verdict asks only that the subject be collision-free)."""
    try:
        result = check_description(text, record.scene, record.lvmrd.graph)
    except DescriptionError:
        return False
    graspable = set(record.free_objects_with_grasps())
    return any(s in graspable for s in result.subject_indices)


def caption_metrics(predictions: Iterable[tuple[SceneRecord, str, list[str]]]) -> dict[str, float]:
    """Percentages over (record, generated sentence, reference sentences) triples; CIDEr-D over the images
    that have references."""
    right = subject = n = 0
    gts: dict[int, list[str]] = {}
    res: dict[int, list[str]] = {}
    for i, (record, text, references) in enumerate(predictions):
        ok, free = judge(text, record)
        right, subject, n = right + ok, subject + free, n + 1
        if references:
            gts[i] = [" ".join(words(r)) for r in references]
            res[i] = [" ".join(words(text)) or "<empty>"]
    if n == 0:
        raise ValueError("no image to score")
    cider = Cider().compute_score(gts, res)[0] if gts else 0.0
    return {"accuracy": 100.0 * right / n, "subject_accuracy": 100.0 * subject / n, "CIDEr-D": 100.0 * float(cider),
            "n": n}
