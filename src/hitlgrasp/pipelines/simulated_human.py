"""A simulated person for experiments: sees the ground truth, reads the robot's explanation with the sentence
checker and, when it is wrong (false in the scene, or its subject not collision-free), corrects it with a
description of a collision-free object, in the root's human phrasing or the held-out phrasing.

Whether the person steps in is seeded per scene: a uniform draw ``u`` and an intervention rate ``r``, stepping
in when ``u < r``, so that the scenes corrected at 25% are among those corrected at 50%.
"""

from __future__ import annotations

import random
from dataclasses import dataclass

from hitlgrasp.data.records import SceneRecord
from hitlgrasp.evaluation.caption_eval import judge
from hitlgrasp.language.heldout import heldout_sentence
from hitlgrasp.pipelines.planner import Correction

PHRASINGS = ("human", "heldout")


def target_object(record: SceneRecord) -> int | None:
    """The object the person asks for: the lowest-index collision-free object with labelled grasps (the
    grasp metric's target), else any collision-free object."""
    with_grasps = record.free_objects_with_grasps()
    if with_grasps:
        return min(with_grasps)
    free = sorted(record.lvmrd.collision_free)
    return free[0] if free else None


@dataclass
class SimulatedHuman:
    record: SceneRecord
    rate: float = 1.0
    seed: int = 0
    phrasing: str = "human"

    def __post_init__(self) -> None:
        if self.phrasing not in PHRASINGS:
            raise ValueError(f"phrasing must be one of {PHRASINGS}")
        if not 0.0 <= self.rate <= 1.0:
            raise ValueError("the intervention rate is a share, 0 to 1")
        self.draw = random.Random(f"intervene-{self.seed}-{self.record.image_id}").random()

    def is_wrong(self, explanation: str) -> bool:
        return not judge(explanation, self.record)[0]

    def correction(self) -> Correction | None:
        """A description of the target object (and its box, for the oracle); None when there is none."""
        target = target_object(self.record)
        if target is None:
            return None
        rng = random.Random(f"correct-{self.seed}-{self.phrasing}-{self.record.image_id}")
        box = list(next(o.box for o in self.record.scene.objects if o.index == target))
        facts = [d for d in self.record.lvmrd.descriptions if d.subject == target and d.grasp]
        if not facts:
            return Correction(None, box)
        if self.phrasing == "human":
            said = [d.text for d in facts if d.style == "human"] or [d.text for d in facts]
            return Correction(rng.choice(sorted(said)), box)
        names = {o.index: o.name for o in self.record.scene.objects}
        fact = rng.choice(sorted(facts, key=lambda d: (d.relation, d.object)))
        return Correction(heldout_sentence(names[fact.subject], fact.relation, names[fact.object], rng), box)

    def __call__(self, explanation: str) -> Correction | None:
        if self.draw >= self.rate or not self.is_wrong(explanation):
            return None
        return self.correction()
