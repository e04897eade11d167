import json

import pytest
import torch

from hitlgrasp.models.region_detector.box_voting import voted_boxes
from hitlgrasp.models.region_detector.config import RegionDetectorConfig
from hitlgrasp.models.region_detector.model import RegionDetector
from tiny import TINY_REGION_DETECTOR


def test_a_kept_box_is_the_score_weighted_mean_of_the_boxes_of_its_class_it_overlaps():
    boxes = torch.tensor([[10.0, 10, 50, 50], [14, 10, 54, 50], [10, 10, 50, 50], [80, 80, 90, 90]])
    scores = torch.tensor([0.6, 0.2, 0.9, 0.5])
    labels = torch.tensor([1, 1, 2, 1])  # the third box is another class's, the fourth lies elsewhere
    voted = voted_boxes(boxes[[0, 3]], labels[[0, 3]], boxes, scores, labels, 0.5)
    assert voted[0].tolist() == pytest.approx([11.0, 10.0, 51.0, 50.0])  # (0.6 * 10 + 0.2 * 14) / 0.8
    assert voted[1].tolist() == boxes[3].tolist()  # alone in its cluster: unchanged
    assert voted_boxes(boxes[:0], labels[:0], boxes, scores, labels, 0.5).shape == (0, 4)


def detector(box_voting: str, crop_classifier: bool = False) -> RegionDetector:
    torch.manual_seed(0)
    crops = {"crop_classifier": {"size": 16, "channels": [4, 8], "hidden": 16}} if crop_classifier else {}
    config = RegionDetectorConfig.model_validate_json(
        json.dumps({**TINY_REGION_DETECTOR, **crops, "box_voting": box_voting}))
    model = RegionDetector(config).eval()
    model.detector.roi_heads.score_thresh = 0.0  # an untrained model scores everything low
    return model


def test_box_voting_moves_only_the_boxes_of_the_same_detections():
    plain, voting = detector("none"), detector("detections")
    assert plain.state_dict().keys() == voting.state_dict().keys()  # the same weights load into either
    images = torch.rand(1, 3, 72, 96)
    before, after = plain.detect(images)[0], voting.detect(images)[0]
    assert torch.equal(before.labels, after.labels) and torch.equal(before.scores, after.scores)
    assert not torch.equal(before.boxes, after.boxes)
    assert ((after.boxes - before.boxes).abs() < 20).all()  # voted within its cluster, not moved away


def test_voting_for_the_crops_only_renames_the_box_heads_own_boxes():
    plain, crops, voting = (detector(mode, crop_classifier=True) for mode in ("none", "crops", "detections"))
    images = torch.rand(1, 3, 72, 96)
    before, renamed, voted = (model.detect(images)[0] for model in (plain, crops, voting))
    # the crops' classes are those of the voted boxes, the boxes those of the box head
    assert torch.equal(renamed.class_scores, voted.class_scores)
    assert not torch.equal(renamed.class_scores, before.class_scores)
    assert set(map(tuple, renamed.boxes.tolist())) <= set(map(tuple, before.boxes.tolist()))
