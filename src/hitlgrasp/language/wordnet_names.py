"""Other English names for the objects, read from WordNet, put back as the class name before grounding.

People say "biro", "brolly" or "jotter"; training said "pen", "umbrella" and "notebook", and a frozen sentence
encoder does not tie rare names to them. ``wordnet_names.tsv`` maps every name WordNet gives one class (its
senses and every sense below them; ``tools/wordnet_names.py`` built it once from WordNet 3.1 and says the
rule) to that class. A name is put back as the class's own name only where the sentence says something the
training text does not (one of its words is not a training word), so what the model learnt to read stays as
it is. The table was built from WordNet and the grammar alone; no held-out sentence chose it. WordNet 3.1
Copyright 2011 by Princeton University; its licence is kept beside the table (``WORDNET_LICENSE``).
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from functools import lru_cache
from importlib import resources

from hitlgrasp.language.grammar import lexicon

TABLE = "wordnet_names.tsv"
MAX_WORDS = 4  # the longest name of the table has four words
WORD = re.compile(r"[a-z0-9]+(?:[-'][a-z0-9]+)*", re.IGNORECASE)
POSSESSIVE = re.compile(r"'s$")


def is_known(word: str, known: frozenset[str]) -> bool:
    """Whether training said the word: each part of a hyphenated word, its possessive left out."""
    return all(part in known for part in re.split(r"[-']", POSSESSIVE.sub("", word)))


@lru_cache(maxsize=1)
def wordnet_table() -> dict[str, str]:
    """Name (lower case, words split by single spaces) -> class."""
    text = resources.files("hitlgrasp.language").joinpath(TABLE).read_text(encoding="utf-8")
    return dict(line.split("\t") for line in text.splitlines() if line)


def singular(word: str) -> list[str]:
    """The word and the forms it may be the plural of ("knives" also as "knife", "boxes" as "box")."""
    forms = [word]
    if word.endswith("ies"):
        forms.append(word[:-3] + "y")
    if word.endswith("ves"):
        forms += [word[:-3] + "f", word[:-3] + "fe"]
    if word.endswith("es"):
        forms.append(word[:-2])
    if word.endswith("s"):
        forms.append(word[:-1])
    return forms


class NameMapper:
    """Rewrites other names of a class as the class's name; ``known``: the words training said. With
    ``heads``, words training never said are also dropped where they stand right before a class's name
    ("combination pliers" -> "pliers"): an English compound names its last word, and words the model never
    read only pull its reading of the name away."""

    def __init__(self, known: Iterable[str], table: dict[str, str] | None = None, heads: bool = False,
                 class_names: Iterable[str] = ()):
        self.known = frozenset(known)
        self.table = wordnet_table() if table is None else table
        self.heads = heads
        self.class_names = frozenset(class_names) or frozenset(lexicon())

    @staticmethod
    def _words(text: str) -> tuple[list[re.Match], list[str]]:
        matches = list(WORD.finditer(text))
        return matches, [m.group(0).lower() for m in matches]

    def _is_known(self, word: str) -> bool:
        return is_known(word, self.known)

    def _lookup(self, words: list[str]) -> str | None:
        """The class a name stands for, its possessive kept ("the stapling machine's left")."""
        if all(self._is_known(w) for w in words):
            return None  # the model read these words in training; leave their meaning to it
        if any(w.endswith("'s") for w in words[:-1]):
            return None  # a possessive ends a name
        head, bare = " ".join(words[:-1]), POSSESSIVE.sub("", words[-1])
        possessive = words[-1][len(bare):]
        for last in singular(bare):
            name = self.table.get(f"{head} {last}".strip())
            if name is not None:
                return name + possessive
        return None

    def _renamed(self, text: str) -> str:
        matches, words = self._words(text)
        pieces, start, k = [], 0, 0
        while k < len(words):
            for length in range(min(MAX_WORDS, len(words) - k), 0, -1):
                name = self._lookup(words[k:k + length])
                if name is not None:
                    pieces += [text[start:matches[k].start()], name]
                    start, k = matches[k + length - 1].end(), k + length
                    break
            else:
                k += 1
        return "".join(pieces) + text[start:]

    def _starts_name(self, words: list[str], k: int) -> bool:
        return any(POSSESSIVE.sub("", " ".join(words[k:k + n])) in self.class_names for n in range(1, MAX_WORDS + 1))

    def _without_modifiers(self, text: str) -> str:
        matches, words = self._words(text)
        pieces, start, k = [], 0, 0
        while k < len(words):
            end = k
            while end < len(words) and not self._is_known(words[end]):
                end += 1
            if end > k and end < len(words) and self._starts_name(words, end):
                pieces.append(text[start:matches[k].start()])
                start, k = matches[end].start(), end
            k += 1
        return "".join(pieces) + text[start:]

    def __call__(self, text: str) -> str:
        """The sentence with each other name of a class replaced by the class's name, longest names first."""
        text = self._renamed(text)
        return self._without_modifiers(text) if self.heads else text
