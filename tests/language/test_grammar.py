import random

from hitlgrasp.language.grammar import add_typo, human_phrasing, lexicon, robot_phrasings
from hitlgrasp.structures.scene import CLASSES


def test_every_synonym_names_one_class():
    table = lexicon()
    assert set(table.values()) == set(CLASSES)
    assert table["cellphone"] == "mobile phone" and table["phone"] == "mobile phone"


def test_robot_phrasings_are_fixed():
    assert robot_phrasings("apple", "on", "notebook")[0] == "apple on notebook"
    assert robot_phrasings("apple", "on", "notebook") == robot_phrasings("apple", "on", "notebook")


def test_typo_changes_one_word_only():
    rng = random.Random(0)
    text = "the apple sitting on top of the notebook"
    typo = add_typo(text, rng)
    changed = [a for a, b in zip(text.split(), typo.split()) if a != b]
    assert len(typo.split()) == len(text.split()) and len(changed) == 1


def test_human_phrasing_varies_with_seed():
    outs = {human_phrasing("mobile phone", "on", "box", random.Random(s)) for s in range(30)}
    assert len(outs) > 5
    assert any("phone" in o and "mobile" not in o for o in outs)
