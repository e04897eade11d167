"""Every shipped training config parses into a model config and training settings, and builds."""

import pytest

from hitlgrasp.engine.trainer import TrainSettings
from hitlgrasp.models.grasp_detector import GraspDetector, GraspDetectorConfig
from hitlgrasp.models.grasp_detector.io import read_run_config
from hitlgrasp.paths import CONFIGS

FILES = sorted(CONFIGS.rglob("*.json"))


def test_configs_are_found():
    assert len(FILES) >= 6


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.stem)
def test_config_builds(path):
    model, train = read_run_config(path)
    settings = TrainSettings.from_json(train)
    assert settings.max_minutes and settings.max_minutes <= 60  # the training budget
    GraspDetector(GraspDetectorConfig.from_json(model))
