import json
from pathlib import Path

import torch
from click.testing import CliRunner
from safetensors.torch import load_file

from hitlgrasp.cli import main
from hitlgrasp.data.detection_dataset import DetectionDataset
from hitlgrasp.models.region_detector.config import RegionDetectorConfig
from hitlgrasp.models.region_detector.model import RegionDetector
from tiny import SAMPLE_SIM
from tiny import TINY_REGION_DETECTOR as TINY
from tiny import train_tiny_detector as _train

TRAINED = ("model.detector.roi_heads.box_head.", "model.detector.roi_heads.box_predictor.")


def test_box_head_stage_trains_only_the_box_head_and_keeps_its_first_weights_for_the_vectors(tmp_path: Path):
    detector = _train(tmp_path, "detector", {})
    tuned = _train(tmp_path, "tuned", {"stage": "box_head", "detector_from": str(detector), "lr": 0.01})
    before, after = load_file(f"{detector}.safetensors"), load_file(f"{tuned}.safetensors")
    head = "model.detector.roi_heads.box_head."
    assert set(after) == set(before) | {f"model.vector_head.{k[len(head):]}" for k in before if k.startswith(head)}
    assert all(torch.equal(before[k], after[k]) for k in before if not k.startswith(TRAINED))  # batch norm too
    assert any(not torch.equal(before[k], after[k]) for k in before if k.startswith(TRAINED))
    assert all(torch.equal(before[head + k[len("model.vector_head."):]], after[k])
               for k in after if k.startswith("model.vector_head."))
    again = _train(tmp_path, "again", {"stage": "box_head", "detector_from": str(tuned), "lr": 0.01})
    retuned = load_file(f"{again}.safetensors")  # the vector head stays the detector's first box head
    assert all(torch.equal(after[k], retuned[k]) for k in after if k.startswith("model.vector_head."))
    out = tmp_path / "m.json"
    result = CliRunner().invoke(main, ["eval", "detector", "--data", str(SAMPLE_SIM), "--checkpoint", str(tuned),
                                       "--limit", "2", "--json", str(out)])
    assert result.exit_code == 0, result.output


def test_region_vectors_come_from_the_vector_head_and_the_loss_from_the_box_head():
    torch.manual_seed(0)
    model = RegionDetector(RegionDetectorConfig.model_validate_json(json.dumps({**TINY, "vector_head": True})))
    model.eval().detector.roi_heads.score_thresh = 0.0
    image = torch.rand(1, 3, 72, 96)  # the model's input size: the detections' boxes are in its pixels
    regions = model.detect(image)[0]
    d = model.detector
    with torch.no_grad():
        batch, _ = d.transform([image[0]])
        pooled = d.roi_heads.box_roi_pool(d.backbone(batch.tensors), [regions.boxes], batch.image_sizes)
        assert torch.allclose(regions.features, model.vector_head(pooled), atol=1e-5)
        assert not torch.allclose(regions.features, d.roi_heads.box_head(pooled), atol=1e-3)
    model.train()
    sample = DetectionDataset(SAMPLE_SIM, "train", 96, 72)[0]
    statistics = d.backbone.body.body.stem[1].running_mean.clone()
    losses = model.box_head_loss(sample.image[None], [sample.targets])
    assert set(losses) == {"loss_classifier", "loss_box_reg"}
    sum(losses.values()).backward()
    assert all(p.grad is not None for p in model.trained_parameters("box_head"))
    assert model.detector.backbone.body.body.stem[0].weight.grad is None
    assert torch.equal(statistics, d.backbone.body.body.stem[1].running_mean)
