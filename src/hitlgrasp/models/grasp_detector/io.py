"""Load a trained grasp detector from a checkpoint (safetensors + JSON), with no network."""

from __future__ import annotations

import json
from pathlib import Path

from hitlgrasp.engine.checkpoint import load_checkpoint, read_info
from hitlgrasp.models.grasp_detector.config import GraspDetectorConfig
from hitlgrasp.models.grasp_detector.model import GraspDetector


def load_detector(checkpoint: Path) -> GraspDetector:
    """``checkpoint`` is a stem, a .safetensors/.json file, or a training folder (its ``best``)."""
    checkpoint = Path(checkpoint)
    if checkpoint.is_dir():
        checkpoint = checkpoint / "best"
    info = read_info(checkpoint)
    model = GraspDetector(GraspDetectorConfig.from_json(info["model_config"]))
    load_checkpoint(checkpoint, model)
    return model.eval()


def read_run_config(path: Path | None) -> tuple[dict, dict]:
    """(model overrides, training settings) from a config JSON file with "model" and "train" keys."""
    if path is None:
        return {}, {}
    data = json.loads(Path(path).read_text())
    unknown = set(data) - {"model", "train"}
    if unknown:
        raise ValueError(f"{path}: unknown sections {', '.join(sorted(unknown))} (expected 'model' and 'train')")
    return data.get("model", {}), data.get("train", {})
