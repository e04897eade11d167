"""Held-out phrasing: how people might say things that the description grammar never says.

Written once by hand and kept out of training (the training text is the grammar's; a test checks that
no synonym here is in its lexicon): other names for the objects, other sentence shapes (questions,
commands, relative clauses, "the one that ..."), other relation words and other typos (a key next to
the right one, a doubled letter). ``hitlgrasp data heldout-queries`` turns a split's scenes into
JSON-lines queries for ``hitlgrasp eval grounding --queries``; docs/grounding.md lists what is here.
"""

from __future__ import annotations

import random

from hitlgrasp.language.grammar import absent_class

__all__ = ["SYNONYMS", "TEMPLATES", "absent_class", "heldout_sentence", "keyboard_typo"]

SYNONYMS: dict[str, tuple[str, ...]] = {
    "box": ("package", "parcel"),
    "banana": ("banana",),
    "notebook": ("jotter", "journal"),
    "screwdriver": ("screw driver", "phillips driver"),
    "toothpaste": ("tube of toothpaste", "paste tube"),
    "apple": ("apple",),
    "stapler": ("staple gun",),
    "mobile phone": ("mobile", "handset", "iphone"),
    "bottle": ("flask", "plastic bottle"),
    "pen": ("ballpoint", "biro"),
    "mouse": ("pc mouse", "wireless mouse"),
    "umbrella": ("brolly", "parasol"),
    "remote controller": ("tv remote", "clicker"),
    "cans": ("soda can", "tin"),
    "tape": ("sellotape", "scotch tape"),
    "knife": ("kitchen knife", "cutter"),
    "wrench": ("monkey wrench",),
    "cup": ("teacup", "coffee cup"),
    "charger": ("power adapter", "charging brick"),
    "badminton": ("birdie", "shuttle"),
    "wallet": ("billfold", "card holder"),
    "wrist developer": ("grip strengthener", "hand exerciser"),
    "glasses": ("specs", "reading glasses"),
    "pliers": ("pincers", "pair of pliers"),
    "headset": ("earphones", "gaming headset"),
    "toothbrush": ("tooth brush",),
    "card": ("credit card", "id card"),
    "paper": ("document", "paper sheet"),
    "towel": ("rag", "napkin"),
    "shaver": ("electric razor", "trimmer"),
    "watch": ("timepiece", "wrist watch"),
}

# {s}: the object meant, {o}: the other object of the fact
TEMPLATES: dict[str, tuple[str, ...]] = {
    "on": (
        "can you grab the {s} on the {o}?",
        "please pick up the {s} perched on the {o}",
        "i want the {s} that's resting upon the {o}",
        "the one that is piled on the {o}, the {s}",
        "which {s}? the one sitting atop the {o}",
        "get me that {s} up on the {o}",
    ),
    "under": (
        "the {s} that the {o} is sitting on",
        "could you take the {s} holding up the {o}?",
        "i need the {s} supporting the {o}",
        "the one with the {o} on top of it, the {s}",
        "grab the {s} lying beneath that {o} please",
    ),
    "left": (
        "can you hand me the {s} to the left of the {o}?",
        "the {s} on the left-hand side of the {o}",
        "i'd like the {s} that's left of that {o}",
        "the one next to the {o} on its left, the {s}",
    ),
    "right": (
        "can you hand me the {s} to the right of the {o}?",
        "the {s} on the right-hand side of the {o}",
        "i'd like the {s} that's right of that {o}",
        "the one next to the {o} on its right, the {s}",
    ),
}

TYPO_RATE = 0.15
KEYBOARD_ROWS = ("qwertyuiop", "asdfghjkl", "zxcvbnm")


def neighbour_key(letter: str, rng: random.Random) -> str:
    for row in KEYBOARD_ROWS:
        if letter in row:
            i = row.index(letter)
            return row[rng.choice([j for j in (i - 1, i + 1) if 0 <= j < len(row)])]
    return letter


def keyboard_typo(word: str, rng: random.Random) -> str:
    """A key next to the right one, or a doubled letter (the grammar's typos swap or drop letters)."""
    j = rng.randrange(1, len(word))
    if rng.random() < 0.5:
        return word[:j] + neighbour_key(word[j], rng) + word[j + 1:]
    return word[:j] + word[j] + word[j:]


def name(cls: str, rng: random.Random) -> str:
    text = rng.choice(SYNONYMS[cls])
    words = text.split()
    long_words = [i for i, w in enumerate(words) if len(w) >= 5 and w.isalpha()]
    if long_words and rng.random() < TYPO_RATE:
        i = rng.choice(long_words)
        words[i] = keyboard_typo(words[i], rng)
    return " ".join(words)


def heldout_sentence(subject: str, relation: str, obj: str, rng: random.Random) -> str:
    return rng.choice(TEMPLATES[relation]).format(s=name(subject, rng), o=name(obj, rng))
