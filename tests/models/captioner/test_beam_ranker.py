import math

import pydantic
import pytest
import torch

from hitlgrasp.models.captioner.beam_ranker import all_features, beam_features, fit, rank
from hitlgrasp.models.captioner.config import BEAM_FEATURES, BeamRanker, CaptionerConfig
from hitlgrasp.models.captioner.model import Caption, Captioner, caption_vocabulary
from hitlgrasp.models.captioner.region_check import choose, explain_batch, final_beams
from hitlgrasp.models.region_detector.model import Regions
from hitlgrasp.structures.scene import CLASSES

SCENE = Regions(torch.tensor([[10.0, 10, 40, 40], [100, 10, 140, 50], [95, 30, 200, 90]]),
                torch.tensor([CLASSES.index(n) for n in ("apple", "cup", "notebook")]),
                torch.tensor([0.9, 0.8, 0.7]), torch.zeros(3, 0))
BEAMS = [Caption("apple on the right of cup", -0.5), Caption("apple on the left of cup", -0.9),
         Caption("tape on cup", -1.0)]


def ranker_reading(index: int, weight: float) -> BeamRanker:
    """A ranker whose score is ``weight`` times one standardised feature."""
    weights = [0.0] * (BEAM_FEATURES + 1)
    weights[index] = weight
    return BeamRanker(width=320, height=240, mean=[0.0] * BEAM_FEATURES, scale=[1.0] * BEAM_FEATURES, weights=weights)


def test_every_beam_has_the_same_features_whether_borne_out_or_not():
    rows = all_features(BEAMS, SCENE, 0.3, 320, 240)
    assert [len(r) for r in rows] == [BEAM_FEATURES] * 3
    assert rows[1][4] == 1.0 and rows[0][4] == 0.0 and rows[2][4] == 0.0  # only "left of" is borne out
    assert rows[1][2] == 0.0 and rows[0][2] == 1.0  # the most probable beam is marked
    unreadable = beam_features(Caption("apple apple", -0.1), 0, -0.1, SCENE, 0.3, 320, 240)
    assert unreadable[3] == 0.0 and unreadable[-47:] == [0.0] * 47


def test_the_ranker_says_the_beam_it_rates_best_and_ties_go_to_the_more_probable():
    assert rank(BEAMS, SCENE, 0.3, ranker_reading(4, 1.0)) is BEAMS[1]  # prefers a borne-out beam
    assert rank(BEAMS, SCENE, 0.3, ranker_reading(0, 1.0)) is BEAMS[0]  # prefers probability
    assert rank(BEAMS, SCENE, 0.3, ranker_reading(0, 0.0)) is BEAMS[0]  # all equal: the first


def test_the_subject_near_the_image_edge_is_a_feature():
    near = Regions(torch.tensor([[0.0, 10, 40, 40], [100, 10, 140, 50]]), SCENE.labels[:2], SCENE.scores[:2],
                   torch.zeros(2, 0))
    row = beam_features(BEAMS[1], 1, -0.5, near, 0.3, 320, 240)
    assert row[20:22] == [1.0, 0.0]  # the apple's box starts at x = 0
    inside = all_features(BEAMS, SCENE, 0.3, 320, 240)[1]
    assert inside[20] == 0.0 and inside[21] == pytest.approx(math.log1p(10.0))


def test_the_subject_class_is_a_feature_even_when_no_region_bears_the_sentence_out():
    rows = all_features(BEAMS, SCENE, 0.3, 320, 240)
    assert rows[1][22 + CLASSES.index("apple")] == 1.0 and sum(rows[1][22:53]) == 1.0
    assert rows[2][22 + CLASSES.index("tape")] == 1.0  # no tape is detected


def test_one_class_named_twice_and_one_box_inside_the_other_are_features():
    nested = Regions(torch.tensor([[10.0, 10, 110, 90], [30, 20, 60, 50], [200, 10, 240, 50]]),
                     torch.tensor([CLASSES.index(n) for n in ("box", "box", "apple")]),
                     torch.tensor([0.9, 0.8, 0.7]), torch.zeros(3, 0))
    stacked = beam_features(Caption("box on box", -0.3), 0, -0.3, nested, 0.3, 320, 240)
    assert stacked[53:] == [1.0, 0.0, 1.0, 1.0]  # the small box lies wholly inside the big one
    beside = beam_features(Caption("apple on the right of box", -0.3), 0, -0.3, nested, 0.3, 320, 240)
    assert beside[53:] == [0.0, 0.0, 0.0, 0.0]  # neither box reaches into the other
    unborne = beam_features(Caption("tape on tape", -0.3), 0, -0.3, nested, 0.3, 320, 240)
    assert unborne[53:] == [1.0, 0.0, 0.0, 0.0]


def test_a_ranker_fitted_on_fewer_features_reads_the_first_ones():
    old = BeamRanker(width=320, height=240, mean=[0.0] * 20, scale=[1.0] * 20, weights=[1.0] + [0.0] * 20)
    assert old.score(all_features(BEAMS, SCENE, 0.3, 320, 240)[0]) == -0.5  # the log-probability alone
    with pytest.raises(ValueError):
        ranker_reading(0, 1.0).score([0.0] * 20)


def test_a_ranker_of_the_wrong_size_is_refused():
    with pytest.raises(pydantic.ValidationError):
        BeamRanker(width=320, height=240, mean=[0.0], scale=[1.0], weights=[0.0, 0.0])
    with pytest.raises(pydantic.ValidationError):
        BeamRanker(width=320, height=240, mean=[0.0] * BEAM_FEATURES, scale=[0.0] * BEAM_FEATURES,
                   weights=[0.0] * (BEAM_FEATURES + 1))


def test_fitting_learns_which_beams_are_right():
    torch.manual_seed(0)
    features = torch.randn(400, BEAM_FEATURES)
    right = (features[:, 4] > 0).float()  # right exactly when feature 4 is high
    ranker = fit(features, right, 1e-4, 320, 240)
    others = max(abs(w) for i, w in enumerate(ranker.weights[:-1]) if i != 4)
    assert ranker.weights[4] > 1.0 and ranker.weights[4] > 5 * others
    assert rank(BEAMS, SCENE, 0.3, ranker) is BEAMS[1]


def test_explaining_uses_the_ranker_when_the_model_has_one():
    vocabulary = tuple(caption_vocabulary(["apple on cup", "notebook left of cup"]))
    config = CaptionerConfig(vocabulary=vocabulary, input_dim=12, class_features=False, d_model=16, layers=1, heads=2,
                             memory_slots=2, feedforward=16, max_words=6, beam_size=4, region_check=True)
    torch.manual_seed(0)
    model = Captioner(config).eval()
    inputs = [torch.rand(3, 12)]
    beams = final_beams(model, inputs, [SCENE])[0][0]
    assert explain_batch(model, inputs, [SCENE])[0].text == choose(beams, SCENE, 0.3).text
    model.config = config.model_copy(update={"beam_ranker": ranker_reading(0, -1.0)})  # the least probable beam
    ranked = explain_batch(model, inputs, [SCENE])[0]
    assert ranked.log_probability == min(b.log_probability for b in beams)
