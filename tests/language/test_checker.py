import random
from pathlib import Path

import pytest

from hitlgrasp.data.lvmrd import build_lvmrd
from hitlgrasp.data.scene_graph import RELATIONS, build_scene_graph
from hitlgrasp.data.vmrd import read_scene
from hitlgrasp.language.checker import DescriptionError, check_description, parse_description
from hitlgrasp.language.grammar import human_phrasing, robot_phrasings


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("toothpaste on box", ("toothpaste", "on", "box")),
        ("toothpaste put above box", ("toothpaste", "on", "box")),
        ("notebook sitting under pliers", ("notebook", "under", "pliers")),
        ("the apple sitting on top of the notebook", ("apple", "on", "notebook")),
        ("pick up the cellphone on the left side of the mug", ("mobile phone", "left", "cup")),
        ("the remote control to the right of the wallet", ("remote controller", "right", "wallet")),
        ("the aple sitting on top of the notebok", ("apple", "on", "notebook")),
    ],
)
def test_parse(text, expected):
    parsed = parse_description(text)
    assert (parsed.subject, parsed.relation, parsed.object) == expected


@pytest.mark.parametrize("text", ["", "   ", "hello there", "apple", "apple and notebook", "x" * 600])
def test_nonsense_is_rejected_with_a_reason(text):
    with pytest.raises(DescriptionError):
        parse_description(text)


def test_every_generated_sentence_reads_back():
    rng = random.Random(0)
    for relation in RELATIONS:
        for _ in range(40):
            for text in robot_phrasings("pliers", relation, "mobile phone"):
                assert parse_description(text).relation == relation
            human = human_phrasing("pliers", relation, "mobile phone", rng)
            parsed = parse_description(human)
            assert (parsed.subject, parsed.relation, parsed.object) == ("pliers", relation, "mobile phone"), human


def test_check_against_paper_example(vmrd_root: Path):
    scene = read_scene(vmrd_root, "00001")
    graph = build_scene_graph(scene)
    result = check_description("phone on notebook", scene, graph)
    assert result.true and result.subject_collision_free and result.subject_indices == (1,)
    result = check_description("box on notebook", scene, graph)
    assert result.true and not result.subject_collision_free
    result = check_description("notebook on box", scene, graph)
    assert not result.true
    result = check_description("banana on box", scene, graph)
    assert not result.subject_on_table and not result.true


def test_all_dataset_descriptions_check_true(vmrd_root: Path):
    scene = read_scene(vmrd_root, "00001")
    ann = build_lvmrd(scene, seed=5)
    for d in ann.descriptions:
        result = check_description(d.text, scene, ann.graph)
        assert result.true, d.text
        assert result.subject_collision_free == d.grasp, d.text
