"""The held-out phrasing is kept apart from what the grammar (the training text) can say."""

import random

from hitlgrasp.language import grammar, heldout
from hitlgrasp.structures.scene import CLASSES


def test_every_class_has_held_out_names_and_none_is_a_grammar_synonym():
    lexicon = grammar.lexicon()
    assert set(heldout.SYNONYMS) == set(CLASSES)
    for cls, names in heldout.SYNONYMS.items():
        for name in names:
            assert name == cls or name not in lexicon, (cls, name)


def test_held_out_templates_are_not_grammar_templates():
    grammar_templates = {t for ts in (*grammar.ROBOT_TEMPLATES.values(), *grammar.HUMAN_TEMPLATES.values()) for t in ts}
    assert not grammar_templates & {t for ts in heldout.TEMPLATES.values() for t in ts}


def test_sentences_are_seeded_and_name_both_objects():
    a = heldout.heldout_sentence("cup", "on", "box", random.Random(3))
    assert a == heldout.heldout_sentence("cup", "on", "box", random.Random(3))
    texts = {heldout.heldout_sentence("cup", "under", "box", random.Random(s)) for s in range(30)}
    assert len(texts) > 5
    assert heldout.absent_class({"cup", "box"}, random.Random(0)) not in {"cup", "box"}


def test_keyboard_typos_change_one_letter_or_double_one():
    rng = random.Random(0)
    for _ in range(20):
        typo = heldout.keyboard_typo("spanner", rng)
        assert typo != "spanner" and len(typo) in (7, 8)


def test_training_paraphrases_say_nothing_of_the_held_out_phrasing():
    from hitlgrasp.language import paraphrase

    held_names = {n for names in heldout.SYNONYMS.values() for n in names} - set(CLASSES)
    lexicon = grammar.lexicon()
    assert set(paraphrase.NAMES) == set(CLASSES)
    for names in paraphrase.NAMES.values():
        assert not set(names) & held_names and not set(names) & set(lexicon)
    own = {t for ts in paraphrase.TEMPLATES.values() for t in ts}
    grammar_templates = {t for ts in (*grammar.ROBOT_TEMPLATES.values(), *grammar.HUMAN_TEMPLATES.values()) for t in ts}
    assert not own & {t for ts in heldout.TEMPLATES.values() for t in ts} and not own & grammar_templates
    texts = {paraphrase.paraphrase("mobile phone", "left", "cup", random.Random(s)) for s in range(40)}
    assert len(texts) > 10 and all("left" in t for t in texts)
