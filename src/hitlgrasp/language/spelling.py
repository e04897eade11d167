"""One-letter typos mended before a sentence is grounded, so that "tooth brussh" reads as "tooth brush".

People type fast: a dropped, doubled, swapped or wrong letter turns a name the text encoder knows into word
pieces it does not. A word that neither the training text nor the encoder's vocabulary holds is replaced by
the one word of the training text one edit away (Norvig's corrector: a deletion, a transposition, a
substitution or an insertion). A word with two or more such neighbours, or none, a short word and a known word
with an English ending ("exerciser", "boxes") are left as typed, so a word people spell right is never swapped
for one the model happens to know. It knows nothing of the held-out or development phrasings: only what
training said and what the encoder knows.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from functools import lru_cache

LETTERS = "abcdefghijklmnopqrstuvwxyz"
MIN_LENGTH = 4  # shorter words have too many neighbours one edit away to guess from
ENDINGS = ("s", "es", "er", "ers", "ed", "ing", "ly")
WORD = re.compile(r"[a-z]+")
TYPED_WORD = re.compile(r"[A-Za-z]+")


def one_edit(word: str) -> set[str]:
    """Every string one deletion, transposition, substitution or insertion away from ``word``."""
    splits = [(word[:i], word[i:]) for i in range(len(word) + 1)]
    near = {a + b[1:] for a, b in splits if b}
    near |= {a + b[1] + b[0] + b[2:] for a, b in splits if len(b) > 1}
    near |= {a + c + b[1:] for a, b in splits if b for c in LETTERS}
    near |= {a + c + b for a, b in splits for c in LETTERS}
    near.discard(word)
    return near


class SpellingCorrector:
    """``targets``: the words a typo may be mended to (the ones training said); ``known``: other words taken
    as spelt right (a text encoder's whole words)."""

    def __init__(self, targets: Iterable[str], known: Iterable[str] = ()):
        self.targets = frozenset(targets)
        self.known = frozenset(known) | self.targets

    def _inflected(self, word: str) -> bool:
        for ending in ENDINGS:
            base = word[: -len(ending)]
            if word.endswith(ending) and (base in self.known or base + "e" in self.known):
                return True
        return False

    def word(self, word: str) -> str:
        if len(word) < MIN_LENGTH or word in self.known or self._inflected(word):
            return word
        found = one_edit(word) & self.targets
        return found.pop() if len(found) == 1 else word

    def __call__(self, text: str) -> str:
        """The sentence with each typo mended (in lower case); every other word as typed."""
        def mend(match: re.Match) -> str:
            typed = match.group(0)
            mended = self.word(typed.lower())
            return typed if mended == typed.lower() else mended

        return TYPED_WORD.sub(mend, text)


def words_of(texts: Iterable[str]) -> set[str]:
    return {w for text in texts for w in WORD.findall(text.lower().replace("{s}", " ").replace("{o}", " "))}


@lru_cache(maxsize=1)
def training_words() -> frozenset[str]:
    """The words of the grammar's names and templates and of the base training paraphrases, which every
    committed grounding file was trained on."""
    from hitlgrasp.language import grammar, paraphrase
    from hitlgrasp.structures.scene import CLASSES

    templates = [t for table in (grammar.ROBOT_TEMPLATES, grammar.HUMAN_TEMPLATES, paraphrase.TEMPLATES)
                 for ts in table.values() for t in ts]
    names = [n for ns in paraphrase.NAMES.values() for n in ns]
    return frozenset(words_of([*grammar.lexicon(), *CLASSES, *names, *templates]))

