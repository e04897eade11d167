"""Development phrasing: a third hand-written way of saying the scenes' facts, for choosing between models.

Choices made on the grammar's val sentences favour what reads the grammar best; choices made on the
held-out phrasing would spend it (its test figure would then be a tuned one). This set is for choosing
among models that differ in how they read other people's words: its names and templates are none of the
grammar's, the training paraphrases' or the held-out set's (tests check all three), and nothing trains
on it. ``hitlgrasp data heldout-queries --phrasing dev`` writes its queries, like the held-out set's.
"""

from __future__ import annotations

import random

from hitlgrasp.language.grammar import add_typo

NAMES: dict[str, tuple[str, ...]] = {
    "box": ("shipping box", "packing box"),
    "banana": ("banana",),
    "notebook": ("spiral notebook", "memo book"),
    "screwdriver": ("turnscrew", "torx driver"),
    "toothpaste": ("dental paste", "paste"),
    "apple": ("apple", "granny smith"),
    "stapler": ("stapling machine",),
    "mobile phone": ("cell", "mobile telephone"),
    "bottle": ("jug", "squeeze bottle"),
    "pen": ("marker", "rollerball"),
    "mouse": ("cordless mouse", "laptop mouse"),
    "umbrella": ("sunshade", "rain shade"),
    "remote controller": ("zapper", "remote handset"),
    "cans": ("beer can", "tin of beans"),
    "tape": ("masking tape", "packing tape"),
    "knife": ("carving knife", "paring knife"),
    "wrench": ("socket wrench", "open-end wrench"),
    "cup": ("espresso cup", "teacup saucer"),
    "charger": ("adapter", "usb charger"),
    "badminton": ("shuttlecock ball", "badminton cock"),
    "wallet": ("coin purse", "money clip"),
    "wrist developer": ("wrist trainer", "grip exerciser"),
    "glasses": ("sunglasses", "reading specs"),
    "pliers": ("needle nose pliers", "combination pliers"),
    "headset": ("earpiece", "headphone"),
    "toothbrush": ("tooth cleaner", "brush"),
    "card": ("business card", "gift card"),
    "paper": ("a4 sheet", "leaflet"),
    "towel": ("dish cloth", "tea towel"),
    "shaver": ("shaving razor", "epilator"),
    "watch": ("digital watch", "fitness tracker"),
}

# {s}: the object meant, {o}: the other object of the fact
TEMPLATES: dict[str, tuple[str, ...]] = {
    "on": (
        "could you lift the {s} sitting on the {o}",
        "the {s}, which is on top of the {o}",
        "pick the {s} stacked on the {o}",
        "{s} on {o} please",
    ),
    "under": (
        "the {s} down beneath the {o}",
        "grab the {s} that has the {o} on it",
        "the {s} carrying the {o}",
        "take the {s} underneath the {o}",
    ),
    "left": (
        "pick up the {s} to the {o}'s left",
        "the {s} placed left of the {o}",
        "take the {s} on the left of the {o}",
    ),
    "right": (
        "pick up the {s} to the {o}'s right",
        "the {s} placed right of the {o}",
        "take the {s} on the right of the {o}",
    ),
}

TYPO_RATE = 0.1


def dev_sentence(subject: str, relation: str, obj: str, rng: random.Random) -> str:
    """One sentence of the fact in the development phrasing, sometimes with a dropped or swapped letter."""
    text = rng.choice(TEMPLATES[relation]).format(s=rng.choice(NAMES[subject]), o=rng.choice(NAMES[obj]))
    return add_typo(text, rng) if rng.random() < TYPO_RATE else text
