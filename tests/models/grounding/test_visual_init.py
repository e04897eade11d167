import json
from pathlib import Path

import pytest
import torch

from hitlgrasp.config import ConfigError
from hitlgrasp.engine.checkpoint import save_checkpoint
from hitlgrasp.models.grounding.training import GroundingTask
from hitlgrasp.models.region_detector.config import RegionDetectorRunConfig
from hitlgrasp.models.region_detector.model import RegionDetector
from tiny import tiny_grounding

DETECTOR = {"width": 96, "height": 72, "channels": [4, 8, 8, 16, 16], "pyramid": 8, "feature_dim": 16,
            "anchor_sizes": [[8], [16], [32]], "rpn_post_nms_train": 20, "rpn_post_nms_test": 10,
            "rois_per_image": 16}
VOCABULARY = ("<pad>", "<unk>", "cup", "on", "box")


def saved_detector(tmp_path: Path, **settings) -> tuple[Path, RegionDetector]:
    config = RegionDetectorRunConfig.model_validate_json(json.dumps({"model": {**DETECTOR, **settings}}))
    torch.manual_seed(1)
    detector = RegionDetector(config.model)
    save_checkpoint(tmp_path / "detector", detector, {"task": "detector", "config": config.to_json()})
    return tmp_path / "detector", detector


def grounding_task(stem: Path, **model) -> GroundingTask:
    config = tiny_grounding(model={"vocabulary": VOCABULARY, "pyramid": 8, **model},
                            train={"visual_init": str(stem)})
    return GroundingTask(config, None)


def test_the_visual_encoder_starts_from_the_detectors_and_can_stay_frozen(tmp_path: Path):
    stem, detector = saved_detector(tmp_path)
    model = grounding_task(stem, freeze_visual=True).build_model()
    for name, value in detector.detector.backbone.body.state_dict().items():
        assert torch.equal(model.visual.state_dict()[name], value), name
    model.train()
    assert not model.visual.training and model.trunk.training
    losses = model(torch.rand(2, 3, 72, 96), torch.tensor([0, 1]), ["cup on box", "box"],
                   [torch.tensor([10.0, 10.0, 40.0, 30.0]), None])
    sum(losses.values()).backward()
    assert all(p.grad is None for p in model.visual.parameters())
    assert model.fuse_image["8"].weight.grad.abs().sum() > 0
    before = model.visual.body.stem[1].running_mean.clone()
    model(torch.rand(2, 3, 72, 96) * 5, torch.tensor([0]), ["cup"], [None])
    assert torch.equal(model.visual.body.stem[1].running_mean, before)  # batch norm keeps its statistics


def test_the_visual_encoder_starts_from_the_encoder_the_region_vectors_read(tmp_path: Path):
    stem, detector = saved_detector(tmp_path, vector_head=True, vector_backbone=True)  # an encoder trained on
    model = grounding_task(stem, freeze_visual=True).build_model()
    for name, value in detector.vector_backbone.body.state_dict().items():
        assert torch.equal(model.visual.state_dict()[name], value), name
    assert not torch.equal(model.visual.body.stem[0].weight, detector.detector.backbone.body.body.stem[0].weight)


def test_a_detector_built_otherwise_or_missing_is_a_config_error(tmp_path: Path):
    stem, _ = saved_detector(tmp_path)
    with pytest.raises(ConfigError, match="not built like model.channels"):
        grounding_task(stem, pyramid=16).build_model()
    with pytest.raises(ConfigError, match="train.visual_init"):
        grounding_task(tmp_path / "nothing").build_model()


def test_a_frozen_encoders_features_are_computed_once_per_image_and_mirror():
    from hitlgrasp.models.grounding.registration import training
    from tiny import SAMPLE_SIM

    config = tiny_grounding(model={"vocabulary": VOCABULARY, "freeze_visual": True})
    task, train_set = training(config, SAMPLE_SIM)
    model = task.build_model().eval()  # no dropout, so that two passes over one batch agree
    batch = [train_set[0], train_set[len(train_set) // 2]]  # an image and its mirror
    calls = []
    encode = model.visual_features
    model.visual_features = lambda images: calls.append(1) or encode(images)
    first = task.batch_loss(model, batch, torch.Generator().manual_seed(0))
    again = task.batch_loss(model, batch, torch.Generator().manual_seed(0))
    assert len(calls) == 1 and len(task._visual_cache) == 2
    for name, value in first.items():
        assert torch.allclose(value, again[name]), name
    fresh = model.visual_features(batch[1].image[None])
    cached = task._visual_cache[(batch[1].image_id, True)]
    assert all(torch.allclose(cached[s].float(), fresh[s][0], atol=1e-2) for s in model.strides)
