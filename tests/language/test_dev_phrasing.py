"""The development phrasing is none of the grammar's, the training paraphrases' or the held-out set's."""

import random

from hitlgrasp.language import dev_phrasing, grammar, heldout, paraphrase
from hitlgrasp.structures.scene import CLASSES
from phrasing_sets import names, templates


def test_its_names_are_no_other_phrasings_names():
    assert set(dev_phrasing.NAMES) == set(CLASSES)
    own = names(dev_phrasing.NAMES)
    assert not own & set(grammar.lexicon())
    assert not own & names(paraphrase.NAMES) and not own & names(heldout.SYNONYMS)
    assert not own & names(paraphrase.WIDE_NAMES)


def test_its_templates_are_no_other_phrasings_templates():
    own = templates(dev_phrasing.TEMPLATES)
    assert set(dev_phrasing.TEMPLATES) == set(heldout.TEMPLATES)
    grammar_templates = templates(grammar.ROBOT_TEMPLATES) | templates(grammar.HUMAN_TEMPLATES)
    assert not own & grammar_templates
    assert not own & templates(paraphrase.TEMPLATES) and not own & templates(heldout.TEMPLATES)
    assert not own & templates(paraphrase.WIDE_TEMPLATES)


def test_sentences_are_seeded_and_vary():
    a = dev_phrasing.dev_sentence("cup", "left", "box", random.Random(5))
    assert a == dev_phrasing.dev_sentence("cup", "left", "box", random.Random(5))
    assert len({dev_phrasing.dev_sentence("cup", "under", "box", random.Random(s)) for s in range(30)}) > 5
