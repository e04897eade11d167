import pytest
import torch

from hitlgrasp.models.captioner.config import CaptionerConfig
from hitlgrasp.models.captioner.model import Caption, Captioner, caption_vocabulary
from hitlgrasp.models.captioner.region_check import (
    backing,
    borne_out,
    choose,
    detected_words,
    every_reading,
    explain_batch,
    readable_first,
    support,
)
from hitlgrasp.models.region_detector.model import Regions
from hitlgrasp.structures.scene import CLASSES


def regions(*rows: tuple[str, list[float], float]) -> Regions:
    return Regions(torch.tensor([box for _, box, _ in rows]), torch.tensor([CLASSES.index(n) for n, _, _ in rows]),
                   torch.tensor([score for _, _, score in rows]), torch.zeros(len(rows), 0))


SCENE = regions(("apple", [10, 10, 40, 40], 0.9), ("cup", [100, 10, 140, 50], 0.8),
                ("notebook", [95, 30, 200, 90], 0.7), ("banana", [150, 100, 190, 120], 0.1))


def test_left_and_right_follow_the_box_centres_and_on_needs_an_overlap():
    assert borne_out("apple on the left of cup", SCENE, 0.3)
    assert not borne_out("apple on the right of cup", SCENE, 0.3)
    assert borne_out("cup right of apple", SCENE, 0.3)
    assert borne_out("cup on notebook", SCENE, 0.3) and borne_out("notebook under cup", SCENE, 0.3)
    assert not borne_out("apple on notebook", SCENE, 0.3)  # their boxes do not meet


def test_absent_weak_or_duplicate_regions_and_unreadable_sentences_bear_nothing_out():
    assert not borne_out("tape on the left of cup", SCENE, 0.3)  # no tape detected
    assert not borne_out("apple on the left of banana", SCENE, 0.3)  # the banana scores below 0.3
    assert borne_out("apple on the left of banana", SCENE, 0.05)
    twins = regions(("cup", [10, 10, 40, 40], 0.9), ("cup", [12, 10, 42, 40], 0.8))
    assert not borne_out("cup on the left of cup", twins, 0.3)  # one cup detected twice is not a pair
    assert not borne_out("", SCENE, 0.3) and not borne_out("apple apple", SCENE, 0.3)


def test_the_most_probable_beam_that_the_regions_bear_out_is_said():
    beams = [Caption("apple on the right of cup", -0.5), Caption("apple on the left of cup", -0.9),
             Caption("cup right of apple", -1.2)]
    assert choose(beams, SCENE, 0.3) is beams[1]
    unsupported = [Caption("tape on cup", -0.2), Caption("pen on cup", -0.4)]
    assert choose(unsupported, SCENE, 0.3) is unsupported[0]


def test_support_is_the_best_pair_of_detection_scores_and_its_weight_trades_it_against_probability():
    assert support("apple on the left of cup", SCENE, 0.3) == pytest.approx(0.9 * 0.8)
    assert support("apple on the right of cup", SCENE, 0.3) == 0.0
    beams = [Caption("cup on notebook", -0.5), Caption("apple on the left of cup", -0.7)]  # 0.56 vs 0.72
    assert choose(beams, SCENE, 0.3) is beams[0]
    assert choose(beams, SCENE, 0.3, support_weight=1.0) is beams[1]  # -0.5 + log 0.56 < -0.7 + log 0.72


def test_backing_names_the_regions_and_pairs_a_sentence_is_held_to():
    found = backing("cup on notebook", SCENE, 0.3)
    assert len(found.boxes) == 3 and found.relation == "on"  # the banana scores below 0.3
    assert found.pairs == [(1, 2)]
    assert backing("apple on the right of cup", SCENE, 0.3).pairs == []
    unreadable = backing("apple apple", SCENE, 0.3)
    assert unreadable.relation is None and unreadable.pairs == []


def test_only_detected_classes_may_be_named_and_the_search_keeps_to_them():
    vocabulary = tuple(caption_vocabulary(["apple on cup", "mobile phone left of notebook", "banana under cup"]))
    allowed = dict(zip(vocabulary, detected_words(vocabulary, SCENE, 0.3).tolist()))
    assert allowed["apple"] and allowed["cup"] and allowed["notebook"] and allowed["on"] and allowed["<eos>"]
    assert not allowed["banana"] and not allowed["mobile"] and not allowed["phone"]  # banana below 0.3, no phone
    assert all(detected_words(vocabulary, regions(), 0.3))  # nothing detected: nothing to hold the search to
    torch.manual_seed(0)
    config = CaptionerConfig(vocabulary=vocabulary, input_dim=12, class_features=False, d_model=16, layers=1,
                             heads=2, memory_slots=2, feedforward=16, max_words=6, beam_size=4,
                             detected_classes_only=True, region_check=False)
    model = Captioner(config).eval()
    for caption in explain_batch(model, [torch.rand(3, 12)] * 4, [SCENE] * 4):
        assert not {"banana", "mobile", "phone"} & set(caption.text.split())


def test_every_reading_offers_a_box_as_each_class_it_scores_as():
    every = torch.zeros(2, len(CLASSES))
    every[0, CLASSES.index("apple")], every[0, CLASSES.index("tape")] = 0.9, 0.4
    every[1, CLASSES.index("cup")] = 0.8
    named = Regions(SCENE.boxes[:2], SCENE.labels[:2], SCENE.scores[:2], torch.zeros(2, 0), every)
    assert not borne_out("tape on the left of cup", named, 0.3)
    assert borne_out("tape on the left of cup", every_reading(named), 0.3)
    assert every_reading(SCENE) is SCENE  # no class scores: as it is


def test_a_readable_explanation_comes_before_one_the_checker_cannot_read():
    beams = [Caption("", -1.0), Caption("sitting on notebook", -1.5), Caption("cup on notebook", -2.0),
             Caption("box on the left of cup", -3.0)]
    ordered = readable_first(beams)
    assert [b.text for b in ordered] == ["cup on notebook", "box on the left of cup", "", "sitting on notebook"]
    assert readable_first(beams[2:]) == beams[2:]  # already readable first: the order stays
    assert readable_first(beams[:2]) == beams[:2]  # nothing readable: the order stays
