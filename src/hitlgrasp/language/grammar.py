"""One grammar, two phrasing styles, for pairwise scene descriptions.

The robot style is the small, regular language the image-to-text model learns
to say; the human style adds synonyms, longer sentences and occasional typos,
as a person typing a correction would. :mod:`hitlgrasp.language.checker` reads
both back with the same lexicon.
"""

from __future__ import annotations

import random

from hitlgrasp.structures.scene import CLASSES

ROBOT_TEMPLATES: dict[str, tuple[str, ...]] = {
    "on": ("{s} on {o}", "{s} put above {o}", "{s} sitting on {o}"),
    "under": ("{s} under {o}", "{s} sitting under {o}", "{s} below {o}"),
    "left": ("{s} left of {o}", "{s} on the left of {o}"),
    "right": ("{s} right of {o}", "{s} on the right of {o}"),
}

HUMAN_TEMPLATES: dict[str, tuple[str, ...]] = {
    "on": (
        "the {s} sitting on top of the {o}",
        "{s} resting on the {o}",
        "pick the {s} that is on the {o}",
        "grab the {s} lying on top of the {o}",
        "the {s} above the {o}",
        "take the {s} which is stacked on the {o}",
    ),
    "under": (
        "the {s} underneath the {o}",
        "the {s} beneath the {o}",
        "{s} lying under the {o}",
        "the {s} that is below the {o}",
    ),
    "left": (
        "the {s} to the left of the {o}",
        "{s} is left of the {o}",
        "pick up the {s} on the left side of the {o}",
    ),
    "right": (
        "the {s} to the right of the {o}",
        "{s} is right of the {o}",
        "pick up the {s} on the right side of the {o}",
    ),
}

# Extra names a person uses; each maps to exactly one class.
SYNONYMS: dict[str, tuple[str, ...]] = {
    "box": ("carton", "cardboard box"),
    "notebook": ("notepad", "exercise book"),
    "mobile phone": ("phone", "cellphone", "cell phone", "smartphone"),
    "bottle": ("water bottle",),
    "mouse": ("computer mouse",),
    "remote controller": ("remote", "remote control"),
    "cans": ("can", "tin can"),
    "tape": ("roll of tape", "tape roll"),
    "wrench": ("spanner",),
    "cup": ("mug",),
    "charger": ("phone charger",),
    "badminton": ("shuttlecock",),
    "wallet": ("purse",),
    "wrist developer": ("hand grip", "grip trainer"),
    "glasses": ("spectacles", "eyeglasses"),
    "headset": ("headphones",),
    "card": ("bank card",),
    "paper": ("sheet of paper",),
    "towel": ("cloth",),
    "shaver": ("razor",),
    "watch": ("wristwatch",),
}

TYPO_RATE = 0.15
# Relation words stay intact under typos, so that every human sentence stays readable.
RELATION_WORDS: dict[str, tuple[str, ...]] = {
    "left": ("left",),
    "right": ("right",),
    "under": ("under", "underneath", "beneath", "below"),
    "on": ("on", "above", "atop", "over", "top", "onto", "stacked"),
}


def class_names(name: str) -> tuple[str, ...]:
    """The canonical name first, then its synonyms."""
    return (name, *SYNONYMS.get(name, ()))


def lexicon() -> dict[str, str]:
    """Every phrase that names a class, mapped to the class."""
    table: dict[str, str] = {}
    for name in CLASSES:
        for phrase in class_names(name):
            table[phrase] = name
    return table


def robot_phrasings(subject: str, relation: str, obj: str) -> list[str]:
    """All robot-style sentences for one fact, in a fixed order."""
    return [t.format(s=subject, o=obj) for t in ROBOT_TEMPLATES[relation]]


def add_typo(text: str, rng: random.Random) -> str:
    """Swap or drop one letter in one word of four or more letters (never a relation word)."""
    protected = {w for words in RELATION_WORDS.values() for w in words}
    words = text.split()
    candidates = [i for i, w in enumerate(words) if len(w) >= 4 and w.isalpha() and w not in protected]
    if not candidates:
        return text
    i = rng.choice(candidates)
    word = words[i]
    j = rng.randrange(1, len(word) - 1)
    if rng.random() < 0.5:
        word = word[:j] + word[j + 1] + word[j] + word[j + 2:]
    else:
        word = word[:j] + word[j + 1:]
    words[i] = word
    return " ".join(words)


def human_phrasing(subject: str, relation: str, obj: str, rng: random.Random) -> str:
    """One human-style sentence: a synonym, a longer template and sometimes a typo."""
    template = rng.choice(HUMAN_TEMPLATES[relation])
    text = template.format(s=rng.choice(class_names(subject)), o=rng.choice(class_names(obj)))
    if rng.random() < TYPO_RATE:
        text = add_typo(text, rng)
    return text


def absent_class(present: set[str], rng: random.Random) -> str:
    """A class that is not in the scene, for a sentence about an object that is not there."""
    return rng.choice([c for c in CLASSES if c not in present])
