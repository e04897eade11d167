"""Grounding queries in the held-out phrasing (``hitlgrasp.language.heldout``) for a split's scenes."""

from __future__ import annotations

import random

from hitlgrasp.data.records import SceneRecords
from hitlgrasp.language.heldout import absent_class, heldout_sentence


def heldout_queries(records: SceneRecords, seed: int = 0, per_image: int = 2) -> list[dict]:
    """Per image, ``per_image`` facts of its scene graph said the held-out way, and one sentence about
    an object that is not there; JSON-ready ``{"image_id", "text", "subject", "style"}``."""
    out = []
    for record in records:
        rng = random.Random(f"heldout-{seed}-{record.image_id}")
        names = {o.index: o.name for o in record.scene.objects}
        facts = sorted({(d.subject, d.relation, d.object) for d in record.lvmrd.descriptions})
        for subject, relation, obj in rng.sample(facts, min(per_image, len(facts))):
            text = heldout_sentence(names[subject], relation, names[obj], rng)
            out.append({"image_id": record.image_id, "text": text, "subject": subject, "style": "heldout"})
        missing = absent_class(set(names.values()), rng)
        other = rng.choice(sorted(names.values()))
        relation = rng.choice(("on", "under", "left", "right"))
        out.append({"image_id": record.image_id, "text": heldout_sentence(missing, relation, other, rng),
                    "subject": None, "style": "heldout-absent"})
    return out
