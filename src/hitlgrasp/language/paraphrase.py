"""Training paraphrases: more ways to say a fact than the grammar's two phrasings, for the grounding model's
sentence head, so that it learns to read a sentence's meaning rather than its few templates.

Written by hand apart from the held-out phrasing (:mod:`hitlgrasp.language.heldout`): no name or template
here is one of its names or templates, nor one of the grammar's (tests check both), so that the held-out
set still measures phrasing that training never saw. The typos are the grammar's own kinds (a swapped or
dropped letter), not the held-out set's.
"""

from __future__ import annotations

import random

from hitlgrasp.language.grammar import add_typo, class_names

NAMES: dict[str, tuple[str, ...]] = {
    "box": ("crate", "storage box"),
    "banana": ("ripe banana", "yellow banana"),
    "notebook": ("copybook", "writing pad"),
    "screwdriver": ("flathead", "screwdriver tool"),
    "toothpaste": ("dentifrice", "toothpaste tube"),
    "apple": ("red apple", "green apple"),
    "stapler": ("desk stapler", "paper stapler"),
    "mobile phone": ("telephone", "android"),
    "bottle": ("drink bottle", "sports bottle"),
    "pen": ("fountain pen", "gel pen"),
    "mouse": ("optical mouse", "usb mouse"),
    "umbrella": ("rain umbrella", "folding umbrella"),
    "remote controller": ("controller", "tv controller"),
    "cans": ("drink can", "aluminium can"),
    "tape": ("duct tape", "adhesive tape"),
    "knife": ("blade", "table knife"),
    "wrench": ("adjustable wrench", "pipe wrench"),
    "cup": ("beaker", "tumbler"),
    "charger": ("wall charger", "charging plug"),
    "badminton": ("feather ball", "badminton ball"),
    "wallet": ("pocketbook", "leather wallet"),
    "wrist developer": ("forearm trainer", "hand gripper"),
    "glasses": ("eyewear", "spectacle frames"),
    "pliers": ("nippers", "gripping pliers"),
    "headset": ("headphone set", "audio headset"),
    "toothbrush": ("dental brush", "electric toothbrush"),
    "card": ("plastic card", "debit card"),
    "paper": ("printout", "page"),
    "towel": ("hand towel", "washcloth"),
    "shaver": ("shaving machine", "electric shaver"),
    "watch": ("analog watch", "smartwatch"),
}

# {s}: the object meant, {o}: the other object of the fact
TEMPLATES: dict[str, tuple[str, ...]] = {
    "on": (
        "the {s} placed on the {o}",
        "fetch the {s} which sits on the {o}",
        "would you pick the {s} that lies on the {o}",
        "{s}, the one on the {o}",
        "i'm after the {s} on top of that {o}",
    ),
    "under": (
        "the {s} with the {o} resting on it",
        "fetch the {s} below that {o}",
        "would you pick the {s} under the {o}",
        "{s}, the one under the {o}",
        "i'm after the {s} that carries the {o}",
    ),
    "left": (
        "the {s} at the left of the {o}",
        "fetch the {s} left of that {o}",
        "would you pick the {s} just left of the {o}",
        "{s}, the one left of the {o}",
    ),
    "right": (
        "the {s} at the right of the {o}",
        "fetch the {s} right of that {o}",
        "would you pick the {s} just right of the {o}",
        "{s}, the one right of the {o}",
    ),
}

TYPO_RATE = 0.15


def paraphrase(subject: str, relation: str, obj: str, rng: random.Random) -> str:
    """One sentence of the fact: a paraphrase template, each class said by any of its names (the grammar's
    or these), sometimes with a typo of the grammar's kind."""
    def name(cls: str) -> str:
        return rng.choice((*class_names(cls), *NAMES[cls]))

    text = rng.choice(TEMPLATES[relation]).format(s=name(subject), o=name(obj))
    return add_typo(text, rng) if rng.random() < TYPO_RATE else text
