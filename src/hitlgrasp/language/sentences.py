"""Whether a typed sentence is something to ground at all: not empty, not huge, made of words."""

from __future__ import annotations

import unicodedata
from functools import lru_cache
from pathlib import Path

from hitlgrasp.language.words import words

MAX_CHARACTERS = 1000


class SentenceError(ValueError):
    """A sentence that cannot be grounded; ``str()`` says why in one line."""


@lru_cache(maxsize=4)
def english_words(vocab_file: str | None = None) -> frozenset[str]:
    """Whole words of a BERT vocabulary (by default the packaged MiniLM's), as a list of English words."""
    if vocab_file is None:
        from hitlgrasp.language.text_encoders import TextEncoderError, default_bert_path

        try:
            vocab_file = str(default_bert_path() / "vocab.txt")
        except TextEncoderError:
            return frozenset()
    path = Path(vocab_file)
    if not path.is_file():
        return frozenset()
    return frozenset(w for w in path.read_text(encoding="utf-8").split() if w.isalpha())


def check_sentence(text: str, known: frozenset[str] | None = None) -> str:
    """The sentence, stripped; SentenceError when it is empty, longer than MAX_CHARACTERS, or has no word
    or too few real words (fewer than half of its words of two or more letters are English words)."""
    control = sorted({f"U+{ord(c):04X}" for c in text if unicodedata.category(c) in ("Cc", "Cf") and not c.isspace()})
    if control:
        raise SentenceError(f"the sentence holds control characters ({', '.join(control[:3])}); type it as text")
    text = " ".join(text.split())
    if not text:
        raise SentenceError("the sentence is empty")
    if len(text) > MAX_CHARACTERS:
        raise SentenceError(f"the sentence has {len(text)} characters; at most {MAX_CHARACTERS} are read")
    letters = [w for w in words(text) if w.isalpha() and len(w) >= 2]
    if not letters:
        raise SentenceError(f"{text!r} has no words to read")
    known = english_words() if known is None else known
    if known and sum(w in known for w in letters) * 2 < len(letters):
        raise SentenceError(f"{text!r} does not read as a sentence (most of its words are not English words)")
    return text
