"""Tiny model and training settings so that tests run in seconds on 2 cores."""

from __future__ import annotations

import torch

from hitlgrasp.data.grasp_dataset import GraspDataset, GraspSample
from hitlgrasp.models.grasp_detector import GraspDetector, GraspDetectorConfig
from hitlgrasp.models.grasp_detector.config import GraspEvalSettings, GraspRunConfig, GraspTrainSettings
from hitlgrasp.paths import SAMPLES

SAMPLE_SIM = SAMPLES / "sim"


def tiny_config(**overrides) -> GraspDetectorConfig:
    values = dict(width=96, height=72, channels=(8, 8, 16), head_dim=32, roi_size=4, anchor_sizes=(4, 8, 14),
                  anchor_ratios=(0.3, 0.5), rpn_batch_per_image=64, rpn_pre_nms_train=200, rpn_post_nms_train=50,
                  rpn_pre_nms_test=100, rpn_post_nms_test=30, roi_positives=16, roi_negatives=16)
    values.update(overrides)
    return GraspDetectorConfig(**values)


def tiny_settings(**overrides) -> GraspTrainSettings:
    values = dict(epochs=1, batch_size=2, lr=1e-3, warmup_steps=2, limit_batches=2, checkpoint_minutes=60,
                  validation_images=2)
    values.update(overrides)
    return GraspTrainSettings(**values)


def tiny_run(model: dict | None = None, train: dict | None = None, **evaluation) -> GraspRunConfig:
    """A whole run config of the tiny detector."""
    return GraspRunConfig(model=tiny_config(**(model or {})), train=tiny_settings(**(train or {})),
                          eval=GraspEvalSettings(**evaluation))


def tiny_kgpn_step(**overrides) -> tuple[GraspDetector, GraspSample]:
    """A tiny K-GPN after one backward pass on the first sample scene, k = its first object."""
    torch.manual_seed(0)
    cfg = tiny_config(**overrides)
    sample = GraspDataset(SAMPLE_SIM, None, cfg.width, cfg.height)[0]
    model = GraspDetector(cfg)
    losses = model(sample.image[None], [sample.targets], [sample.object_boxes[0]], torch.Generator().manual_seed(0))
    total = sum(losses.values())
    assert torch.isfinite(total)
    total.backward()
    return model, sample


def tiny_grounding(encoder: str = "transformer", **overrides):
    """A tiny grounding run config for the sample scenes (96x72 input)."""
    from hitlgrasp.models.grounding.config import GroundingConfig, GroundingRunConfig, GroundingTrainSettings

    model = dict(width=96, height=72, channels=(4, 8, 8, 16, 16), encoder=encoder, embed_dim=16, fusion_dim=16,
                 transformer_dim=16, transformer_layers=1, transformer_heads=2, transformer_feedforward=32,
                 anchors=((8, 8), (12, 12), (16, 16), (20, 20), (24, 24), (28, 28), (32, 32), (40, 40), (48, 48)))
    model.update(overrides.pop("model", {}))
    train = dict(epochs=1, batch_size=2, lr=3e-3, warmup_steps=1, limit_batches=2, checkpoint_minutes=60,
                 sentences_per_image=3, validation_images=2)
    train.update(overrides.pop("train", {}))
    return GroundingRunConfig(model=GroundingConfig(**model), train=GroundingTrainSettings(**train), **overrides)


# region detector settings (a dict, as a config file holds them)
TINY_REGION_DETECTOR = {"width": 96, "height": 72, "channels": [8, 8, 16, 16, 16], "pyramid": 16, "feature_dim": 32,
                        "anchor_sizes": [[8], [16], [32]], "rpn_post_nms_train": 50, "rpn_post_nms_test": 20,
                        "rois_per_image": 32}

TINY_TRAIN = {"epochs": 1, "batch_size": 4, "limit_batches": 2, "validation_images": 2, "warmup_steps": 1}


def cli_train(task: str, model: dict, out, tmp_path, *extra: str, train: dict | None = None):
    """``hitlgrasp train TASK`` on the sample scenes with a tiny config (``model`` keys, ``train`` keys or
    TINY_TRAIN), through the command line; the click result."""
    import json

    from click.testing import CliRunner

    from hitlgrasp.cli import main

    config = tmp_path / f"tiny_{task}.json"
    config.write_text(json.dumps({"model": model, "train": TINY_TRAIN if train is None else train}))
    return CliRunner().invoke(main, ["train", task, "--data", str(SAMPLE_SIM), "--config", str(config), *extra,
                                     "--out", str(out), "--quiet"])


def train_tiny_detector(tmp_path, name: str, train: dict):
    """``hitlgrasp train detector`` with the tiny detector and these ``train`` keys, two steps of two images, into
    ``tmp_path / name``; its ``best`` checkpoint stem (a failed run fails the test)."""
    result = cli_train("detector", TINY_REGION_DETECTOR, tmp_path / name, tmp_path,
                       train={**TINY_TRAIN, "batch_size": 2, **train})
    assert result.exit_code == 0, result.output
    return tmp_path / name / "best"
