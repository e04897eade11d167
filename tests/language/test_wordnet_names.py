"""Other English names are read as the class they name; what training said, and other words, stay as typed."""

from hitlgrasp.language.spelling import training_words
from hitlgrasp.language.wordnet_names import NameMapper, singular, wordnet_table
from hitlgrasp.structures.scene import CLASSES


def mapper() -> NameMapper:
    return NameMapper(training_words())


def test_the_table_names_only_our_classes_in_lower_case():
    table = wordnet_table()
    assert len(table) > 100 and set(table.values()) <= set(CLASSES)
    assert all(name == name.lower().strip() and "_" not in name and "  " not in name for name in table)
    assert table["biro"] == "pen" and table["wristwatch"] == "watch"


def test_other_names_become_the_class_name_and_the_rest_of_the_sentence_stays_as_typed():
    read = mapper()
    assert read("Can you grab the Biro on the box?") == "Can you grab the pen on the box?"
    assert read("the brolly, left of the jotter") == "the umbrella, left of the notebook"
    assert read("grab the earphones please") == "grab the headset please"  # a plural of a table name
    assert read("the coffee cup under it") == "the cup under it"  # the longest name wins


def test_words_training_said_and_words_the_table_lacks_are_left_alone():
    read = mapper()
    assert "mug" in training_words() and "spanner" in training_words()
    assert read("the mug on the spanner") == "the mug on the spanner"
    assert read("the gizmo on the flat box") == "the gizmo on the flat box"  # "flat" is no box
    assert read("") == ""


def test_a_possessive_name_keeps_its_possessive_and_known_words_before_it_stay():
    read = mapper()
    assert read("left of the stapling machine's box") == "left of the stapler's box"
    assert read("the pen to the brolly's right") == "the pen to the umbrella's right"
    assert {"shaving", "razor"} <= training_words()
    assert read("to the shaving razor's left") == "to the shaving razor's left"  # training's own words


def test_a_mapper_reads_any_table_it_is_given():
    read = NameMapper({"the", "on"}, {"thingamajig": "cup", "big red thing": "box"})
    assert read("the thingamajigs on the big red thing") == "the cup on the box"


def test_singular_offers_each_plural_form():
    assert {"knife", "knives"} <= set(singular("knives")) and "box" in singular("boxes")
    assert "battery" in singular("batteries") and singular("pen") == ["pen"]


def test_with_heads_unknown_words_right_before_a_class_name_are_dropped():
    read = NameMapper(training_words(), heads=True)
    assert read("lift the combination pliers, please") == "lift the pliers, please"
    assert read("the needle nose pliers on the Box") == "the pliers on the Box"
    assert read("the biro under the open-end wrench") == "the pen under the wrench"  # after the table's names
    assert read("to the combination pliers's left") == "to the pliers's left"
    assert "red" in training_words() and read("the red apple") == "the red apple"  # words training said stay
    assert read("the gizmo on the box") == "the gizmo on the box"  # not before a class's name
    assert mapper()("lift the combination pliers") == "lift the combination pliers"  # off by default
