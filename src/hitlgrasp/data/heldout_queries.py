"""Grounding queries in a phrasing training never sees, for a split's scenes: the held-out phrasing
(``hitlgrasp.language.heldout``, for reporting) or the development phrasing
(``hitlgrasp.language.dev_phrasing``, for choosing between models)."""

from __future__ import annotations

import random
from collections.abc import Callable

from hitlgrasp.data.records import SceneRecords
from hitlgrasp.language.dev_phrasing import dev_sentence
from hitlgrasp.language.heldout import absent_class, heldout_sentence

PHRASINGS: dict[str, Callable[[str, str, str, random.Random], str]] = {"heldout": heldout_sentence,
                                                                       "dev": dev_sentence}


def heldout_queries(records: SceneRecords, seed: int = 0, per_image: int = 2, phrasing: str = "heldout"
                    ) -> list[dict]:
    """Per image, ``per_image`` facts of its scene graph said in ``phrasing``, and one sentence about an
    object that is not there; JSON-ready ``{"image_id", "text", "subject", "style"}``."""
    if phrasing not in PHRASINGS:
        raise ValueError(f"unknown phrasing {phrasing!r} (one of {', '.join(PHRASINGS)})")
    say = PHRASINGS[phrasing]
    # the held-out set's draws stay what they were before the development phrasing existed
    prefix = "heldout" if phrasing == "heldout" else f"heldout-{phrasing}"
    out = []
    for record in records:
        rng = random.Random(f"{prefix}-{seed}-{record.image_id}")
        names = {o.index: o.name for o in record.scene.objects}
        facts = sorted({(d.subject, d.relation, d.object) for d in record.lvmrd.descriptions})
        for subject, relation, obj in rng.sample(facts, min(per_image, len(facts))):
            text = say(names[subject], relation, names[obj], rng)
            out.append({"image_id": record.image_id, "text": text, "subject": subject, "style": phrasing})
        missing = absent_class(set(names.values()), rng)
        other = rng.choice(sorted(names.values()))
        relation = rng.choice(("on", "under", "left", "right"))
        out.append({"image_id": record.image_id, "text": say(missing, relation, other, rng),
                    "subject": None, "style": f"{phrasing}-absent"})
    return out
