import pytest

from hitlgrasp.evaluation.metrics import box_iou, grounding_accuracy, recall_precision
from hitlgrasp.structures.grasp import Grasp

TRUTH = Grasp(50, 50, 0, 20, 10)
GOOD = Grasp(51, 50, 5, 20, 10)
BAD = Grasp(150, 50, 0, 20, 10)


def test_recall_and_precision_by_hand():
    # image 1: correct at rank 2; image 2: never correct; image 3: correct at ranks 1 and 3
    predictions = [[BAD, GOOD, BAD], [BAD, BAD, BAD], [GOOD, BAD, GOOD]]
    truths = [[TRUTH], [TRUTH], [TRUTH]]
    m = recall_precision(predictions, truths, cutoffs=(1, 3))
    assert m["R@1"] == pytest.approx(100 / 3)
    assert m["R@3"] == pytest.approx(200 / 3)
    assert m["P@1"] == pytest.approx(100 / 3)
    assert m["P@3"] == pytest.approx(100 * (1 / 3 + 0 + 2 / 3) / 3)


def test_default_keys():
    m = recall_precision([[GOOD]], [[TRUTH]])
    assert list(m) == ["R@1", "R@3", "R@5", "R@10", "P@1", "P@3", "P@5", "P@10"]
    assert m["R@10"] == 100.0 and m["P@10"] == pytest.approx(10.0)


def test_grounding_accuracy():
    assert box_iou((0, 0, 10, 10), (5, 0, 15, 10)) == pytest.approx(1 / 3)
    acc = grounding_accuracy([(0, 0, 10, 10), (0, 0, 10, 10)], [(1, 0, 11, 10), (5, 0, 15, 10)])
    assert acc == pytest.approx(50.0)
    with pytest.raises(ValueError):
        grounding_accuracy([], [])
