import json
from pathlib import Path

import torch
from safetensors.torch import load_file

from hitlgrasp.models.region_detector.config import RegionDetectorConfig
from hitlgrasp.models.region_detector.model import RegionDetector
from tiny import TINY_REGION_DETECTOR as TINY
from tiny import train_tiny_detector as _train

BACKBONE, VECTOR_BACKBONE = "model.detector.backbone.", "model.vector_backbone."
KEPT = ("model.vector_head.", VECTOR_BACKBONE)


def test_encoder_stage_trains_the_detector_and_keeps_the_region_vectors_path_as_it_was(tmp_path: Path):
    detector = _train(tmp_path, "detector", {})
    tuned = _train(tmp_path, "tuned", {"stage": "encoder", "detector_from": str(detector), "lr": 0.01})
    before, after = load_file(f"{detector}.safetensors"), load_file(f"{tuned}.safetensors")
    assert {k for k in after if not k.startswith(KEPT)} == set(before)
    assert any(not torch.equal(before[k], after[k]) for k in before if k.startswith(BACKBONE))
    for key in (k for k in after if k.startswith(VECTOR_BACKBONE)):  # the encoder as the detector trained it
        assert torch.equal(after[key], before[BACKBONE + key[len(VECTOR_BACKBONE):]])
    head = "model.detector.roi_heads.box_head."
    assert all(torch.equal(after[k], before[head + k[len("model.vector_head."):]])
               for k in after if k.startswith("model.vector_head."))
    again = _train(tmp_path, "again", {"stage": "encoder", "detector_from": str(tuned), "lr": 0.01})
    retuned = load_file(f"{again}.safetensors")  # a second round keeps the first detector's vectors
    assert all(torch.equal(after[k], retuned[k]) for k in after if k.startswith(KEPT))


def test_vectors_and_the_shared_pyramid_come_from_the_frozen_copy_of_the_encoder():
    torch.manual_seed(0)
    config = RegionDetectorConfig.model_validate_json(json.dumps({**TINY, "vector_head": True,
                                                                  "vector_backbone": True}))
    model = RegionDetector(config).eval()
    model.detector.roi_heads.score_thresh = 0.0
    image = torch.rand(1, 3, 72, 96)
    regions, pyramid = model.detect_with_pyramid(image)
    assert model.shared_encoder is model.vector_backbone.body
    d = model.detector
    with torch.no_grad():
        batch, _ = d.transform([image[0]])
        own = model.vector_backbone(batch.tensors)
        pooled = d.roi_heads.box_roi_pool(own, [regions[0].boxes], batch.image_sizes)
        assert torch.allclose(regions[0].features, model.vector_head(pooled), atol=1e-5)
        assert all(torch.allclose(pyramid[int(k)], v, atol=1e-5) for k, v in own.items())
        assert not torch.allclose(pyramid[8], d.backbone(batch.tensors)["8"], atol=1e-3)
