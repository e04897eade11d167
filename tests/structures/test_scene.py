import pytest

from hitlgrasp.structures.scene import (
    CLASSES,
    SceneObject,
    canonical_class,
    find_cycle,
    rests_on_pairs,
    tree_lists_from_pairs,
)


def test_31_classes_in_reference_order():
    assert len(CLASSES) == 31
    assert CLASSES[0] == "box" and CLASSES[7] == "mobile phone" and CLASSES[-1] == "watch"


def test_canonical_class_normalises_spelling():
    assert canonical_class(" Mobile Phone ") == "mobile phone"
    assert canonical_class("mobilephone") == "mobile phone"
    with pytest.raises(ValueError, match="unknown class"):
        canonical_class("spaceship")


def test_children_rest_on_parent():
    phone = SceneObject(1, "mobile phone", (0, 0, 1, 1), fathers=(2,))
    box = SceneObject(2, "box", (0, 0, 1, 1), children=(1,))
    assert rests_on_pairs([phone, box]) == {(1, 2)}
    # one side of the tree is enough
    assert rests_on_pairs([SceneObject(2, "box", (0, 0, 1, 1), children=(1,))]) == {(1, 2)}


def test_tree_lists_round_trip():
    pairs = {(1, 2), (2, 3)}
    assert tree_lists_from_pairs(pairs, 2) == ((3,), (1,))


def test_find_cycle():
    assert find_cycle({(1, 2), (2, 3)}) is None
    cycle = find_cycle({(1, 2), (2, 3), (3, 1)})
    assert cycle is not None and cycle[0] == cycle[-1]
