"""A new name after a determiner is read as its nearest training name's class; everything else stays as typed."""

import torch

from hitlgrasp.language.name_neighbours import MAX_NAME_WORDS, NameNeighbours

AXES = {"box": 0, "pen": 1, "purse": 2}  # the training names
# phrase -> its vector before normalising: near one class, between two, or near none
VECTORS = {"parcel": (0.9, 0.2, 0, 0), "box lid": (0.9, 0, 0, 0.1), "a4": (0, 1, 0, 0), "thing": (0.5, 0.5, 0, 0),
           "gizmo": (0, 0, 0, 1), "leather purse": (0, 0, 1, 0), "parcel down": (0, 0, 0, 1),
           "parcel holding": (0, 0, 1, 0)}


def fake_embed(texts: list[str]) -> torch.Tensor:
    rows = []
    for text in texts:
        row = torch.zeros(4)
        if text in AXES:
            row[AXES[text]] = 1.0
        else:
            row = torch.tensor(VECTORS.get(text, (0, 0, 0, 1)), dtype=torch.float32)
        rows.append(torch.nn.functional.normalize(row, dim=0))
    return torch.stack(rows)


KNOWN = {"the", "a", "on", "of", "left", "pick", "up", "box", "pen", "purse", "wallet", "beneath", "which", "is",
         "you"}


def reader(bare_names: bool = False) -> NameNeighbours:
    return NameNeighbours(fake_embed, KNOWN, {"box": "box", "pen": "pen", "purse": "wallet"}, threshold=0.5,
                          margin=0.1, bare_names=bare_names)


def test_a_new_name_after_a_determiner_becomes_its_nearest_class():
    read = reader()
    assert read("pick up the Parcel on the pen") == "pick up the box on the pen"
    assert read("the pen left of the parcel's") == "the pen left of the box's"  # the possessive stays
    assert read("the leather purse on a box") == "the wallet on a box"  # with the training name word after it


def test_a_shorter_run_is_tried_when_the_whole_run_is_near_nothing():
    assert reader()("the parcel down beneath the pen") == "the box down beneath the pen"


def test_a_new_word_after_a_word_of_a_training_name_is_read_with_it():
    assert reader()("the box lid on the pen") == "the box on the pen"  # "box" is known, "lid" is not


def test_a_word_right_before_an_article_is_no_part_of_the_name_before_it():
    read = reader()
    assert read("the parcel holding the pen") == "the box holding the pen"  # not "parcel holding": a wallet
    assert read("the leather purse, which is on a box") == "the wallet, which is on a box"  # "which": a clause


def test_with_bare_names_a_name_after_a_relation_word_or_before_one_at_the_start_is_read_too():
    read = reader(bare_names=True)
    assert read("parcel on pen") == "box on pen" and read("pen left of parcel") == "pen left of box"
    assert read("the pen on parcel's") == "the pen on box's"
    assert read("could you pick up the parcel") == "could you pick up the box"  # "could" ends before no relation
    assert reader()("pen left of parcel") == "pen left of parcel"  # off by default


def test_words_under_three_letters_are_never_taken_for_typos():
    assert reader()("the a4 on the box") == "the pen on the box"  # "a4" is one edit from "a"


def test_far_names_close_calls_words_after_no_determiner_and_typos_stay_as_typed():
    read = reader()
    assert read("the gizmo on the box") == "the gizmo on the box"  # near no training name
    assert read("the thing on the box") == "the thing on the box"  # as near a box as a pen
    assert read("parcel on the box") == "parcel on the box"  # no determiner before it
    assert read("the boxe on the pen") == "the boxe on the pen"  # one edit from "box": a typo
    assert read("the box on the pen") == "the box on the pen" and read("") == ""
    assert read("the purse on a box") == "the purse on a box"  # a training name is never read again


def test_a_run_longer_than_a_name_is_looked_up_only_as_far_as_a_name_goes():
    looked_up: list[str] = []

    def embed(texts: list[str]) -> torch.Tensor:
        looked_up.extend(texts)
        return fake_embed(texts)

    read = NameNeighbours(embed, KNOWN, {"box": "box", "pen": "pen", "purse": "wallet"}, threshold=0.5, margin=0.1)
    read("the " + "gizmo " * 200 + "on the box")
    phrases = [p for p in looked_up if "gizmo" in p]
    assert phrases and max(len(p.split()) for p in phrases) <= MAX_NAME_WORDS

