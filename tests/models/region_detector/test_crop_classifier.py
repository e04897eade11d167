import json
import shutil
from pathlib import Path

import pytest
import torch
from click.testing import CliRunner
from safetensors.torch import load_file
from torchvision.ops import box_iou, roi_align

from hitlgrasp.cli import main
from hitlgrasp.models.region_detector.config import CropClassifierConfig, RegionDetectorConfig
from hitlgrasp.models.region_detector.crop_classifier import CropClassifier, size_features, square_boxes, training_boxes
from hitlgrasp.models.region_detector.model import RegionDetector
from hitlgrasp.structures.scene import CLASSES
from tiny import SAMPLE_SIM
from tiny import TINY_REGION_DETECTOR as TINY

TINY_CROPS = {"size": 16, "channels": [4, 8], "hidden": 16}


def test_square_boxes_share_the_centre_and_cover_the_longer_side():
    squares = square_boxes(torch.tensor([[10.0, 20.0, 50.0, 30.0]]), 1.5)
    assert torch.allclose(squares, torch.tensor([[0.0, -5.0, 60.0, 55.0]]))


def test_training_boxes_name_their_object_or_the_background():
    truth = torch.tensor([[10.0, 10.0, 40.0, 30.0], [60.0, 40.0, 90.0, 70.0]])
    classes = torch.tensor([3, 7])
    config = CropClassifierConfig(jitter=0.1, loose_jitter=0.6)
    boxes, targets = training_boxes(truth, classes, config, torch.Generator().manual_seed(0))
    assert len(boxes) == len(targets) > 0
    best, which = box_iou(boxes, truth).max(1)
    named = targets > 0
    assert torch.equal(targets[named], classes[which[named]] + 1) and (best[named] >= 0.5).all()
    assert (best[~named] < 0.3).all()
    empty, none = training_boxes(torch.zeros(0, 4), torch.zeros(0, dtype=torch.long), config, torch.Generator())
    assert empty.shape == (0, 4) and none.shape == (0,)


def test_crops_see_the_region_and_its_size():
    classifier = CropClassifier(CropClassifierConfig.model_validate_json(json.dumps(TINY_CROPS))).eval()
    images = torch.rand(2, 3, 72, 96)
    boxes = [torch.tensor([[10.0, 10.0, 30.0, 40.0]]), torch.tensor([[0.0, 0.0, 20.0, 20.0], [5.0, 5.0, 90.0, 70.0]])]
    assert classifier(images, boxes).shape == (3, 32)
    assert classifier(images, [torch.zeros(0, 4), torch.zeros(0, 4)]).shape == (0, 32)
    same_pixels_bigger_box = [boxes[0], torch.tensor([[0.0, 0.0, 20.0, 20.0], [5.0, 5.0, 95.0, 72.0]])]
    assert not torch.allclose(classifier(images, boxes)[2], classifier(images, same_pixels_bigger_box)[2])


def test_the_crop_classifier_names_every_detection_and_duplicates_merge():
    torch.manual_seed(0)
    config = RegionDetectorConfig.model_validate_json(json.dumps({**TINY, "crop_classifier": TINY_CROPS}))
    model = RegionDetector(config)
    model.eval().detector.roi_heads.score_thresh = 0.0
    head = model.crop_classifier.head[-1]
    with torch.no_grad():  # every crop: class 5, surely
        head.weight.zero_()
        head.bias.fill_(-10.0)
        head.bias[5 + 1] = 10.0
    regions = model.detect(torch.rand(1, 3, 72, 96))[0]
    assert len(regions.boxes) > 0 and (regions.labels == 5).all()
    assert len(regions.features) == len(regions.boxes)
    overlap = box_iou(regions.boxes, regions.boxes) - torch.eye(len(regions.boxes))
    assert (overlap <= model.config.nms_threshold + 1e-6).all()
    assert (regions.scores[:-1] >= regions.scores[1:]).all()
    assert regions.class_scores.shape == (len(regions.boxes), len(CLASSES))
    assert torch.allclose(regions.class_scores[torch.arange(len(regions.boxes)), regions.labels], regions.scores)
    assert (regions.class_scores.argmax(1) == 5).all()


def test_only_the_best_detections_are_cropped_and_the_rest_keep_the_box_heads_class_and_score():
    torch.manual_seed(0)
    settings = {**TINY, "score_threshold": 0.0, "crop_classifier": {**TINY_CROPS, "max_crops": 2}}
    config = RegionDetectorConfig.model_validate_json(json.dumps(settings))
    model = RegionDetector(config).eval()
    model.detector.roi_heads.score_thresh = 0.0
    head = model.crop_classifier.head[-1]
    with torch.no_grad():  # every crop: class 5, surely
        head.weight.zero_()
        head.bias.fill_(-10.0)
        head.bias[5 + 1] = 10.0
    image = torch.rand(1, 3, 72, 96)
    seen: list[int] = []
    classify = model.crop_classifier.forward

    def counting(images, boxes, flip=None):
        seen.append(sum(map(len, boxes)))
        return classify(images, boxes, flip)

    model.crop_classifier.forward = counting
    regions = model.detect(image)[0]
    assert seen == [2]
    uncropped = regions.labels != 5  # the box head's own classes, scored as it scored them
    assert uncropped.any() and (regions.labels == 5).sum() <= 2
    assert torch.allclose(regions.class_scores[uncropped].sum(1), regions.scores[uncropped])
    assert (regions.scores[:-1] >= regions.scores[1:]).all()


def _write_config(path: Path, model: dict, train: dict) -> Path:
    path.write_text(json.dumps({"model": model, "train": {"epochs": 1, "batch_size": 2, "limit_batches": 2,
                                                          "validation_images": 2, "warmup_steps": 1, **train}}))
    return path


def test_crop_stage_trains_only_the_classifier_on_the_frozen_detector(tmp_path: Path):
    runner = CliRunner()
    detector_run = tmp_path / "detector"
    result = runner.invoke(main, ["train", "detector", "--data", str(SAMPLE_SIM), "--config",
                                  str(_write_config(tmp_path / "d.json", TINY, {})), "--out", str(detector_run),
                                  "--quiet"])
    assert result.exit_code == 0, result.output
    crops = _write_config(tmp_path / "c.json", {"crop_classifier": TINY_CROPS},
                          {"stage": "crop_classifier", "detector_from": str(detector_run / "best")})
    result = runner.invoke(main, ["train", "detector", "--data", str(SAMPLE_SIM), "--config", str(crops),
                                  "--out", str(tmp_path / "crops"), "--quiet"])
    assert result.exit_code == 0, result.output
    before = load_file(str(detector_run / "best.safetensors"))
    after = load_file(str(tmp_path / "crops" / "best.safetensors"))
    assert {k for k in after if not k.startswith("model.crop_classifier.")} == set(before)
    assert all(torch.equal(before[k], after[k]) for k in before)
    assert any(k.startswith("model.crop_classifier.") for k in after)
    info = json.loads((tmp_path / "crops" / "best.json").read_text())
    assert info["config"]["model"]["pyramid"] == TINY["pyramid"]  # the detector's own settings kept
    out = tmp_path / "m.json"
    result = runner.invoke(main, ["eval", "detector", "--data", str(SAMPLE_SIM), "--checkpoint",
                                  str(tmp_path / "crops" / "best"), "--limit", "2", "--json", str(out)])
    assert result.exit_code == 0, result.output
    assert 0 <= json.loads(out.read_text())["mAP@0.5"] <= 100
    again = _write_config(tmp_path / "again.json", {"crop_classifier": TINY_CROPS},
                          {"stage": "crop_classifier", "detector_from": str(tmp_path / "crops" / "best")})
    result = runner.invoke(main, ["train", "detector", "--data", str(SAMPLE_SIM), "--config", str(again),
                                  "--out", str(tmp_path / "again"), "--quiet"])  # from a detector with crops
    assert result.exit_code == 0, result.output
    retrained = load_file(str(tmp_path / "again" / "best.safetensors"))
    assert all(torch.equal(before[k], retrained[k]) for k in before)


@pytest.mark.parametrize("model, train, message", [
    ({"crop_classifier": TINY_CROPS}, {"stage": "crop_classifier"}, "train.detector_from"),
    ({}, {"stage": "crop_classifier", "detector_from": "nowhere/best"}, "model.crop_classifier"),
    ({"crop_classifier": TINY_CROPS}, {"stage": "crop_classifier", "detector_from": "nowhere/best"}, "nowhere"),
])
def test_crop_stage_refuses_a_missing_detector_or_classifier(tmp_path: Path, model, train, message):
    result = CliRunner().invoke(main, ["train", "detector", "--data", str(SAMPLE_SIM), "--config",
                                       str(_write_config(tmp_path / "c.json", model, train)),
                                       "--out", str(tmp_path / "run"), "--quiet"])
    assert result.exit_code != 0 and message in result.output


def test_inference_folds_batch_norm_and_follows_weight_changes():
    torch.manual_seed(0)
    classifier = CropClassifier(CropClassifierConfig.model_validate_json(json.dumps(TINY_CROPS)))
    images, boxes = torch.rand(1, 3, 72, 96), [torch.tensor([[10.0, 10.0, 30.0, 40.0], [40.0, 5.0, 90.0, 60.0]])]
    classifier.train()
    for _ in range(3):  # running statistics away from their start
        classifier(images, boxes)
    classifier.eval()
    folded = classifier(images, boxes)
    with torch.no_grad():
        reference = classifier.head(torch.cat([classifier.body(
            roi_align(images, [square_boxes(boxes[0], classifier.config.margin)], (16, 16), 1.0, 2, True)).mean((2, 3)),
            size_features(boxes[0])], 1))
    assert torch.allclose(folded, reference, atol=1e-5)
    with torch.no_grad():
        classifier.body[0][0].weight.mul_(2.0)  # a changed weight is folded again
    assert not torch.allclose(classifier(images, boxes), folded, atol=1e-5)


def test_extra_roots_add_every_image_and_its_mirror(tmp_path: Path):
    from hitlgrasp.config import ConfigError
    from hitlgrasp.data.records import SceneRecords
    from hitlgrasp.models.region_detector.config import RegionDetectorRunConfig
    from hitlgrasp.models.region_detector.registration import training

    extra = tmp_path / "other_seed"
    shutil.copytree(SAMPLE_SIM, extra)

    def config(*roots: Path) -> RegionDetectorRunConfig:
        return RegionDetectorRunConfig.model_validate_json(json.dumps(
            {"model": TINY, "train": {"extra_roots": [str(root) for root in roots]}}))

    _, alone = training(config(), SAMPLE_SIM)
    _, more = training(config(extra), SAMPLE_SIM)
    assert len(more) == len(alone) + 2 * len(SceneRecords(extra, None))
    assert more[len(alone)].image_id == SceneRecords(extra, None)[0].image_id
    for root, message in ((SAMPLE_SIM, "unseen"), (tmp_path / "nowhere", "not a directory")):
        with pytest.raises(ConfigError, match=message):
            training(config(root), SAMPLE_SIM)
