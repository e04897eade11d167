"""The training paraphrases, both sets, stay apart from the held-out and development phrasings, word by word."""

import random
import re

from hitlgrasp.language import dev_phrasing, grammar, heldout, paraphrase
from hitlgrasp.structures.scene import CLASSES
from phrasing_sets import names, templates


def words(texts: set[str]) -> set[str]:
    return {w for text in texts for w in re.findall(r"[a-z']+", text.replace("{s}", " ").replace("{o}", " "))}


GRAMMAR_TEMPLATES = templates(grammar.ROBOT_TEMPLATES) | templates(grammar.HUMAN_TEMPLATES)
# what training said before the wide set: a word of these may recur, any other held-out or dev word may not
KNOWN_WORDS = (words(set(grammar.lexicon()) | set(CLASSES) | names(paraphrase.NAMES))
               | words(GRAMMAR_TEMPLATES | templates(paraphrase.TEMPLATES)))


def test_the_wide_set_covers_every_class_and_relation_with_new_names_and_templates():
    assert set(paraphrase.WIDE_NAMES) == set(CLASSES)
    assert set(paraphrase.WIDE_TEMPLATES) == set(paraphrase.TEMPLATES)
    wide = names(paraphrase.WIDE_NAMES)
    assert not wide & (set(grammar.lexicon()) | names(paraphrase.NAMES))
    assert not templates(paraphrase.WIDE_TEMPLATES) & (GRAMMAR_TEMPLATES | templates(paraphrase.TEMPLATES))


def test_the_wide_set_says_no_word_of_the_held_out_or_development_phrasing_that_training_did_not_say_before():
    for other_names, other_templates in ((heldout.SYNONYMS, heldout.TEMPLATES),
                                         (dev_phrasing.NAMES, dev_phrasing.TEMPLATES)):
        theirs = words(names(other_names)) - KNOWN_WORDS
        assert not words(names(paraphrase.WIDE_NAMES)) & theirs
        assert not names(paraphrase.WIDE_NAMES) & names(other_names)
        said = words(templates(other_templates)) - KNOWN_WORDS
        assert not words(templates(paraphrase.WIDE_TEMPLATES)) & said
        assert not templates(paraphrase.WIDE_TEMPLATES) & templates(other_templates)


def test_only_wide_paraphrases_draw_from_the_wide_set():
    wide_only = names(paraphrase.WIDE_NAMES)
    plain = {paraphrase.paraphrase("cup", "on", "box", random.Random(s)) for s in range(300)}
    wide = {paraphrase.paraphrase("cup", "on", "box", random.Random(s), wide=True) for s in range(300)}
    assert not any(n in text for text in plain for n in wide_only)
    assert any(n in text for text in wide for n in wide_only)
    assert paraphrase.paraphrase("cup", "left", "box", random.Random(4), wide=True) == \
        paraphrase.paraphrase("cup", "left", "box", random.Random(4), wide=True)
