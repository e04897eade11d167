import numpy as np
import torch

from hitlgrasp.evaluation.detection_eval import average_precision, mean_average_precision


def test_perfect_detections_score_one_hundred():
    boxes = torch.tensor([[0.0, 0, 10, 10], [20, 20, 40, 40]])
    labels = torch.tensor([1, 2])
    result = mean_average_precision([(boxes, labels, torch.tensor([0.9, 0.8]), boxes, labels)])
    assert result["mAP"] == 100.0


def test_a_duplicate_a_wrong_class_and_a_miss_cost_what_voc_says():
    truth = torch.tensor([[0.0, 0, 10, 10], [20, 20, 40, 40]])
    true_labels = torch.tensor([1, 1])
    # the best detection is right, the second a duplicate of it (false), the third of another class
    boxes = torch.tensor([[0.0, 0, 10, 10], [0.5, 0, 10, 10], [20, 20, 40, 40]])
    labels = torch.tensor([1, 1, 2])
    result = mean_average_precision([(boxes, labels, torch.tensor([0.9, 0.8, 0.7]), truth, true_labels)])
    # class 1: recall 0.5 at precision 1, never more: AP 0.5; class 2 has no true box, so it is not averaged
    assert result["mAP"] == 50.0 and set(result) == {"mAP", "AP/1"}


def test_average_precision_makes_precision_monotone():
    assert average_precision(np.array([0.5, 0.5, 1.0]), np.array([1.0, 0.5, 0.67])) == 0.5 + 0.5 * 0.67
