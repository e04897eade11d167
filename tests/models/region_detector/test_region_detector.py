import json
from pathlib import Path

import torch
from click.testing import CliRunner

from hitlgrasp.cli import main
from hitlgrasp.data.detection_dataset import DetectionDataset
from hitlgrasp.models.region_detector.config import RegionDetectorConfig
from hitlgrasp.models.region_detector.model import RegionDetector
from tiny import SAMPLE_SIM, TINY_REGION_DETECTOR

TINY = TINY_REGION_DETECTOR


def tiny_detector() -> RegionDetector:
    torch.manual_seed(0)
    return RegionDetector(RegionDetectorConfig.model_validate_json(json.dumps(TINY)))


def test_training_losses_reach_the_backbone():
    model = tiny_detector().train()
    sample = DetectionDataset(SAMPLE_SIM, "train", 96, 72, flip=True)[0]
    losses = model(sample.image[None], [sample.targets])
    assert set(losses) == {"loss_classifier", "loss_box_reg", "loss_objectness", "loss_rpn_box_reg"}
    sum(losses.values()).backward()
    assert model.detector.backbone.body.body.stem[0].weight.grad.abs().sum() > 0


def test_dense_class_loss_is_added_on_the_pyramid_and_teaches_the_backbone():
    torch.manual_seed(0)
    model = RegionDetector(RegionDetectorConfig.model_validate_json(json.dumps({**TINY, "dense_class_head": True})))
    sample = DetectionDataset(SAMPLE_SIM, "train", 96, 72, class_maps=True)[0]
    assert sample.class_map.shape == (72, 96) and sample.class_map.max() > 0
    losses = model.train()(sample.image[None], [sample.targets], sample.class_map[None], 1.0)
    assert "loss_dense_class" in losses and losses["loss_dense_class"] > 0
    losses["loss_dense_class"].backward()
    assert model.dense_classes["8"].weight.grad.abs().sum() > 0
    assert model.detector.backbone.body.body.stem[0].weight.grad.abs().sum() > 0
    assert "loss_dense_class" not in model(sample.image[None], [sample.targets], sample.class_map[None], 0.0)


def test_detections_come_with_one_feature_vector_each_in_the_image_pixels():
    model = tiny_detector().eval()
    model.detector.roi_heads.score_thresh = 0.0  # an untrained model scores everything low
    images = torch.rand(2, 3, 72, 96)
    regions = model.detect(images)
    assert len(regions) == 2
    for r in regions:
        assert r.features.shape == (len(r.boxes), 32) and r.labels.min() >= 0 and len(r.names) == len(r.boxes)
        assert (r.boxes[:, 2] <= 96).all() and (r.boxes[:, 3] <= 72).all()


def test_mirrored_samples_mirror_their_boxes():
    data = DetectionDataset(SAMPLE_SIM, "train", 96, 72, flip=True)
    plain, mirrored = data[0], data[len(data.records)]
    assert torch.allclose(mirrored.boxes[:, 0], 96 - plain.boxes[:, 2]) and torch.equal(mirrored.classes,
                                                                                         plain.classes)


def test_train_and_eval_detector_from_the_command_line(tmp_path: Path):
    config = tmp_path / "tiny.json"
    config.write_text(json.dumps({"model": TINY, "train": {"epochs": 1, "batch_size": 2, "limit_batches": 2,
                                                           "validation_images": 2, "warmup_steps": 1}}))
    runner = CliRunner()
    result = runner.invoke(main, ["train", "detector", "--data", str(SAMPLE_SIM), "--config", str(config), "--out",
                                  str(tmp_path / "run"), "--quiet"])
    assert result.exit_code == 0, result.output
    out = tmp_path / "m.json"
    result = runner.invoke(main, ["eval", "detector", "--data", str(SAMPLE_SIM), "--checkpoint",
                                  str(tmp_path / "run" / "best"), "--limit", "2", "--json", str(out)])
    assert result.exit_code == 0, result.output
    metrics = json.loads(out.read_text())
    assert 0 <= metrics["mAP@0.5"] <= 100 and metrics["images"] == 2
