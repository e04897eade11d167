"""Typos are mended to words training said; words spelt right, new words and guesses are left alone."""

from hitlgrasp.language.spelling import SpellingCorrector, one_edit, training_words

KNOWN = {"jug", "leaflet", "exercise", "box", "birds", "bird"}


def corrector() -> SpellingCorrector:
    return SpellingCorrector(training_words(), KNOWN)


def test_one_edit_holds_deletions_swaps_substitutions_and_insertions():
    near = one_edit("cup")
    assert {"cp", "ucp", "cap", "cuup", "cups"} <= near and "cup" not in near and "cpa" not in near


def test_the_four_kinds_of_typo_are_mended_to_the_training_words():
    mend = corrector()
    assert mend("grab the tooth brussh") == "grab the tooth brush"  # doubled letter
    assert mend("the wrnech on the box") == "the wrench on the box"  # swapped letters
    assert mend("the notebok left of the mug") == "the notebook left of the mug"  # dropped letter
    assert mend("the stapler on the bix") == "the stapler on the bix"  # short words: too many neighbours
    assert mend("The Knife ON the Towek") == "The Knife ON the towel"  # a wrong letter; the rest as typed


def test_words_spelt_right_new_words_and_ambiguous_typos_are_left_as_typed():
    mend = corrector()
    assert "stapler" in training_words() and "leaflet" not in training_words()
    assert mend("the leaflet under the jug") == "the leaflet under the jug"  # the encoder knows them
    assert mend("the hand exerciser") == "the hand exerciser"  # a known word with an English ending
    assert mend("the zorblax") == "the zorblax"  # nothing one edit away
    assert one_edit("towl") & training_words() == {"towel", "tool"} and mend("towl") == "towl"  # two guesses
    assert one_edit("cans") & training_words() and mend("cans") == "cans"  # a training word is never changed


def test_an_empty_or_wordless_sentence_stays_as_it_is():
    assert corrector()("") == "" and corrector()("?! 42") == "?! 42"
