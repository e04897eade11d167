"""Training paraphrases: more ways to say a fact than the grammar's two phrasings, for the grounding model's
sentence head, so that it learns to read a sentence's meaning rather than its few templates.

Written by hand apart from the held-out phrasing (:mod:`hitlgrasp.language.heldout`): no name or template
here is one of its names or templates, nor one of the grammar's (tests check both), so that the held-out
set still measures phrasing that training never saw. The typos are the grammar's own kinds (a swapped or
dropped letter), not the held-out set's. ``WIDE_NAMES`` and ``WIDE_TEMPLATES`` (the eighteenth session) are a
second, larger hand-written set on the same terms, also apart from the development phrasing
(:mod:`hitlgrasp.language.dev_phrasing`), which chooses whether they help; ``paraphrase(..., wide=True)``
draws from both sets.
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

WIDE_NAMES: dict[str, tuple[str, ...]] = {
    "box": ("cardboard case", "shoe box", "small box"),
    "banana": ("banana fruit", "fresh banana"),
    "notebook": ("composition book", "school notebook", "ruled pad"),
    "screwdriver": ("slotted screwdriver", "flat screwdriver", "precision screwdriver"),
    "toothpaste": ("mint gel", "dental cream", "toothcream"),
    "apple": ("fuji apple", "apple fruit", "crisp apple"),
    "stapler": ("office stapler", "heavy stapler", "stapler tool"),
    "mobile phone": ("cellular phone", "mobile device", "touchscreen phone"),
    "bottle": ("glass bottle", "milk bottle", "bottle of water"),
    "pen": ("ink pen", "writing pen", "felt pen"),
    "mouse": ("scroll mouse", "desk mouse", "mouse device"),
    "umbrella": ("sun umbrella", "compact umbrella", "golf umbrella"),
    "remote controller": ("remote unit", "media remote", "channel changer"),
    "cans": ("beverage can", "cola can", "canned drink"),
    "tape": ("electrical tape", "tape reel", "sticky tape"),
    "knife": ("butter knife", "chef knife", "steak knife"),
    "wrench": ("torque wrench", "box wrench", "adjustable spanner"),
    "cup": ("paper cup", "plastic cup", "ceramic cup"),
    "charger": ("mains plug", "phone plug", "charging block"),
    "badminton": ("badminton cork", "feathered cork"),
    "wallet": ("pocket wallet", "leather pouch", "slim wallet"),
    "wrist developer": ("spring grip", "forearm gripper", "grip spring"),
    "glasses": ("optical glasses", "glasses frame", "prescription glasses"),
    "pliers": ("wire pliers", "cutting pliers", "plier tool"),
    "headset": ("bluetooth headset", "head phones", "studio headphones"),
    "toothbrush": ("manual toothbrush", "kids toothbrush", "bamboo toothbrush"),
    "card": ("membership card", "access card", "key card"),
    "paper": ("letter paper", "flyer", "blank sheet"),
    "towel": ("bath towel", "face cloth", "terry towel"),
    "shaver": ("razor shaver", "foil shaver", "rotary shaver"),
    "watch": ("sports watch", "dress watch", "quartz watch"),
}

WIDE_TEMPLATES: dict[str, tuple[str, ...]] = {
    "on": (
        "grab the {s} that is lying on the {o}",
        "pass over the {s} on the {o}",
        "do you see the {s} on the {o}? take that one",
        "the {s} laid over the {o}",
        "go for the {s} set on the {o}",
        "where's the {s} on the {o}? pick it",
        "it's the {s}, the one that lies on the {o}",
    ),
    "under": (
        "grab the {s} that the {o} lies on",
        "the {s} the {o} is resting on",
        "pass over the {s} under that {o}",
        "do you see the {s} below the {o}? take that one",
        "the {s} at the bottom, under the {o}",
        "go for the {s} with the {o} on it",
        "it's the {s}, the one that the {o} was put on",
    ),
    "left": (
        "grab the {s} that is left of the {o}",
        "pass over the {s} left of that {o}",
        "do you see the {s} to the left of the {o}? take that one",
        "the {s} lying left of the {o}",
        "go for the {s} on the left, by the {o}",
        "it's the {s}, the one left of the {o}",
    ),
    "right": (
        "grab the {s} that is right of the {o}",
        "pass over the {s} right of that {o}",
        "do you see the {s} to the right of the {o}? take that one",
        "the {s} lying right of the {o}",
        "go for the {s} on the right, by the {o}",
        "it's the {s}, the one right of the {o}",
    ),
}

TYPO_RATE = 0.15


def paraphrase(subject: str, relation: str, obj: str, rng: random.Random, wide: bool = False) -> str:
    """One sentence of the fact: a paraphrase template, each class said by any of its names (the grammar's
    or these), sometimes with a typo of the grammar's kind; ``wide``: from the second set as well."""
    extra_names = WIDE_NAMES if wide else {}
    templates = (*TEMPLATES[relation], *(WIDE_TEMPLATES[relation] if wide else ()))

    def name(cls: str) -> str:
        return rng.choice((*class_names(cls), *NAMES[cls], *extra_names.get(cls, ())))

    text = rng.choice(templates).format(s=name(subject), o=name(obj))
    return add_typo(text, rng) if rng.random() < TYPO_RATE else text
