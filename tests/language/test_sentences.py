import pytest

from hitlgrasp.language.sentences import MAX_CHARACTERS, SentenceError, check_sentence

KNOWN = frozenset("the mug on box can you grab a".split())


@pytest.mark.parametrize(("text", "words"), [
    ("", "empty"), ("   \n ", "empty"), ("x" * (MAX_CHARACTERS + 1), "characters"), ("?? !! 42", "no words"),
    ("qwpoeiru zxmcnvb", "does not read"), ("the mug\x00 on the box", "control characters"),
])
def test_sentences_that_cannot_be_grounded(text, words):
    with pytest.raises(SentenceError, match=words):
        check_sentence(text, KNOWN)


def test_sentences_with_typos_or_unknown_names_still_pass():
    assert check_sentence("  can you grab the  mugg on the box? ", KNOWN) == "can you grab the mugg on the box?"
    assert check_sentence("the gizmo on the box", KNOWN)


def test_tabs_and_newlines_are_only_spaces():
    assert check_sentence("the mug\ton the\nbox", KNOWN) == "the mug on the box"
