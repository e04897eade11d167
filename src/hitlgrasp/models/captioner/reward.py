"""The self-critical reward: CIDEr-D (pycocoevalcap's scorer) against the image's target sentences, with
the document frequencies of the whole training corpus, optionally weighted by whether subjects are right."""

from __future__ import annotations

from collections import defaultdict

import numpy as np
from pycocoevalcap.cider.cider_scorer import CiderScorer

from hitlgrasp.data.scene_graph import SceneGraph, collision_free_objects
from hitlgrasp.language.checker import DescriptionError, parse_description
from hitlgrasp.structures.scene import Scene


class _CorpusSized(list):
    """The batch's references, reporting the corpus's size: pycocoevalcap takes log(len(refs)) as the
    idf numerator, which must match the corpus that the document frequencies came from."""

    def __init__(self, items: list, size: int):
        super().__init__(items)
        self.size = size

    def __len__(self) -> int:
        return self.size


class CorpusCiderD:
    """CIDEr-D of sentences against references with fixed corpus document frequencies (as M² and SCST do:
    a batch alone is too small a corpus for idf)."""

    def __init__(self, corpus: list[list[str]]):
        scorer = CiderScorer(n=4, sigma=6.0)
        for refs in corpus:
            scorer.cook_append(None, refs)
        scorer.compute_doc_freq()
        self.document_frequency = dict(scorer.document_frequency)
        self.size = len(corpus)

    def scores(self, sentences: list[str], references: list[list[str]]) -> np.ndarray:
        scorer = CiderScorer(n=4, sigma=6.0)
        for sentence, refs in zip(sentences, references):
            scorer.cook_append(sentence, refs)
        scorer.document_frequency = defaultdict(float, self.document_frequency)
        scorer.crefs = _CorpusSized(scorer.crefs, self.size)
        return np.array(scorer.compute_cider())


def subject_is_free(text: str, scene: Scene, graph: SceneGraph) -> bool:
    """Whether the sentence's subject names an object on the table that can be picked without disturbing
    another (whatever the rest of the sentence says)."""
    try:
        subject = parse_description(text).subject
    except DescriptionError:
        return False
    free = set(collision_free_objects(scene, graph))
    return any(o.name == subject and o.index in free for o in scene.objects)


def weighted_rewards(cider: np.ndarray, subject_free: np.ndarray, mode: str,
                     checked: np.ndarray | None = None) -> np.ndarray:
    """CIDEr-D as the self-critical reward, weighted as ``mode`` says (see the config); ``checked``: whether
    each sentence is true with a collision-free subject (for "checked")."""
    if mode == "batch":
        return cider * float(subject_free.mean())
    if mode == "sentence":
        return cider * subject_free
    if mode == "checked":
        if checked is None:
            raise ValueError("the checked reward needs each sentence's verdict")
        return cider * checked
    return cider
