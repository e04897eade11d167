import torch

from hitlgrasp.models.captioner.model import Caption
from hitlgrasp.models.captioner.region_check import borne_out, choose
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
