"""Read a description back into (subject, relation, object) and check it against a scene.

Scores generated explanations, validates a person's correction and drives the
simulated human. Typos are tolerated by fuzzy matching of single words.
"""

from __future__ import annotations

import difflib
import functools
import re
from dataclasses import dataclass

from hitlgrasp.data.scene_graph import SceneGraph, collision_free_objects
from hitlgrasp.language.grammar import RELATION_WORDS as _RELATION_TABLE
from hitlgrasp.language.grammar import lexicon
from hitlgrasp.structures.scene import Scene

# Checked in this order: "on the left of" is left, "on top of" is on.
RELATION_WORDS: tuple[tuple[str, tuple[str, ...]], ...] = tuple(
    (relation, _RELATION_TABLE[relation]) for relation in ("left", "right", "under", "on")
)
_FUZZY_CUTOFF = 0.8
MAX_SENTENCE_CHARS = 500


class DescriptionError(ValueError):
    """A sentence that cannot be read as a scene description."""


@dataclass(frozen=True)
class ParsedDescription:
    subject: str
    relation: str
    object: str


@dataclass(frozen=True)
class CheckResult:
    parsed: ParsedDescription
    subject_on_table: bool
    object_on_table: bool
    true: bool
    subject_collision_free: bool
    matches: tuple[tuple[int, int], ...]  # (subject index, object index) pairs for which it holds

    @property
    def subject_indices(self) -> tuple[int, ...]:
        return tuple(sorted({s for s, _ in self.matches}))


def _tokens(text: str) -> list[str]:
    return re.findall(r"[a-z]+", text.lower())


def _fuzzy(word: str, vocabulary: list[str]) -> str | None:
    if len(word) < 4:
        return None
    close = difflib.get_close_matches(word, vocabulary, n=1, cutoff=_FUZZY_CUTOFF)
    return close[0] if close else None


@functools.cache
def _phrase_tables() -> tuple[list[tuple[list[str], str]], list[str], dict[str, str]]:
    """The class phrases (words, class), longest first; the one-word phrases, sorted; each one-word phrase's
    class. Built once: the robot reads every beam it considers."""
    table = lexicon()
    phrases = sorted(((p.split(), c) for p, c in table.items()), key=lambda pc: -len(pc[0]))
    single_words = sorted({p[0] for p, _ in phrases if len(p) == 1})
    return phrases, single_words, {p: c for p, c in table.items() if " " not in p}


def _find_classes(tokens: list[str]) -> list[tuple[int, int, str]]:
    """Class mentions as (start, end, class), longest phrase first, left to right."""
    phrases, single_words, single_class = _phrase_tables()
    found: list[tuple[int, int, str]] = []
    i = 0
    while i < len(tokens):
        for words, cls in phrases:
            if tokens[i:i + len(words)] == words:
                found.append((i, i + len(words), cls))
                i += len(words)
                break
        else:
            relation_word = any(tokens[i] in words for _, words in RELATION_WORDS)
            guess = None if relation_word else _fuzzy(tokens[i], single_words)
            if guess:
                found.append((i, i + 1, single_class[guess]))
            i += 1
    return found


def _find_relation(tokens: list[str]) -> str | None:
    vocabulary = [w for _, words in RELATION_WORDS for w in words]
    normalised = [t if t in vocabulary else (_fuzzy(t, vocabulary) or t) for t in tokens]
    for relation, words in RELATION_WORDS:
        if any(t in words for t in normalised):
            return relation
    return None


@functools.lru_cache(maxsize=4096)
def parse_description(text: str) -> ParsedDescription:
    """(subject class, relation, object class); DescriptionError with a plain reason otherwise. Kept for
    recent sentences (the result is immutable): the beam ranker reads each beam's sentence twice."""
    if not text or not text.strip():
        raise DescriptionError("the description is empty")
    if len(text) > MAX_SENTENCE_CHARS:
        raise DescriptionError(f"the description is longer than {MAX_SENTENCE_CHARS} characters")
    tokens = _tokens(text)
    mentions = _find_classes(tokens)
    if len(mentions) < 2:
        named = ", ".join(c for _, _, c in mentions) or "none"
        raise DescriptionError(f"a description names two objects, e.g. 'apple on notebook' (objects found: {named})")
    (_, s_end, subject), (o_start, _, obj) = mentions[0], mentions[1]
    relation = _find_relation(tokens[s_end:o_start])
    if relation is None:
        raise DescriptionError("no relation (on, under, left, right) between the two objects")
    return ParsedDescription(subject, relation, obj)


def check_description(text: str, scene: Scene, graph: SceneGraph) -> CheckResult:
    """Whether the sentence is true in ``scene`` and whether its subject is collision-free."""
    parsed = parse_description(text)
    subjects = [o.index for o in scene.objects if o.name == parsed.subject]
    objects = [o.index for o in scene.objects if o.name == parsed.object]
    matches = tuple(
        (s, o) for s in subjects for o in objects if s != o and graph.holds(s, parsed.relation, o)
    )
    free = set(collision_free_objects(scene, graph))
    return CheckResult(
        parsed=parsed,
        subject_on_table=bool(subjects),
        object_on_table=bool(objects),
        true=bool(matches),
        subject_collision_free=any(s in free for s, _ in matches),
        matches=matches,
    )
