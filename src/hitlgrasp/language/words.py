"""Words of a sentence: lower-case tokens, the left/right swap of a mirrored image, a word vocabulary."""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Iterable

WORD = re.compile(r"[a-z0-9]+|[^\sa-z0-9]")
_SIDES = re.compile(r"\b(left|right)\b", re.IGNORECASE)
PAD, UNKNOWN = "<pad>", "<unk>"


def words(text: str) -> list[str]:
    """Lower-case words and punctuation marks, in order."""
    return WORD.findall(text.lower())


def swap_left_right(text: str) -> str:
    """The sentence as it reads in the horizontally mirrored image ("left" and "right" swapped, case kept)."""

    def swap(match: re.Match) -> str:
        word = match.group(0)
        other = "right" if word.lower() == "left" else "left"
        return other.capitalize() if word[0].isupper() else other

    return _SIDES.sub(swap, text)


class Vocabulary:
    """Word ids for the randomly initialised encoder: 0 is padding, 1 every word not seen in training."""

    def __init__(self, tokens: list[str]):
        if tokens[:2] != [PAD, UNKNOWN]:
            raise ValueError("a vocabulary starts with the padding and unknown-word tokens")
        self.tokens = tokens
        self.ids = {t: i for i, t in enumerate(tokens)}

    @classmethod
    def build(cls, texts: Iterable[str], min_count: int = 1) -> Vocabulary:
        counts = Counter(w for t in texts for w in words(t))
        kept = sorted(w for w, c in counts.items() if c >= min_count)
        return cls([PAD, UNKNOWN, *kept])

    def __len__(self) -> int:
        return len(self.tokens)

    def encode(self, text: str, max_tokens: int) -> list[int]:
        return [self.ids.get(w, 1) for w in words(text)][:max_tokens] or [1]
