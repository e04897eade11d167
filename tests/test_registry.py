"""The task registry: tasks found by name, models built from the task a checkpoint records."""

import json
from pathlib import Path

import pytest
import torch

from hitlgrasp.engine.checkpoint import CheckpointError, save_checkpoint
from hitlgrasp.models.grasp_detector import GraspDetector
from hitlgrasp.paths import DEFAULT_GRASP_WEIGHTS
from hitlgrasp.registry import checkpoint_config, get_task, load, load_model, tasks
from tiny import tiny_config, tiny_run


def test_grasp_is_registered_with_everything_a_command_needs():
    assert "grasp" in tasks()
    spec = get_task("grasp")
    assert spec.config_class().model.use_k and callable(spec.training) and spec.eval_options()
    with pytest.raises(KeyError, match="registered tasks: .*grasp"):
        get_task("nonsense")


def saved(tmp_path: Path, info: dict, model: GraspDetector | None = None) -> Path:
    torch.manual_seed(0)
    return save_checkpoint(tmp_path / "ckpt", model or GraspDetector(tiny_config()), info).with_suffix("")


def test_load_model_builds_the_task_the_checkpoint_names(tmp_path: Path):
    config = tiny_run(flip_test=True)
    stem = saved(tmp_path, {"task": "grasp", "config": config.to_json()})
    loaded = load(stem)
    assert isinstance(loaded.model, GraspDetector) and not loaded.model.training
    assert loaded.config == config and loaded.config.eval.flip_test
    assert isinstance(load_model(tmp_path / "ckpt.json"), GraspDetector)


def test_a_checkpoint_of_before_the_sections_still_loads(tmp_path: Path):
    model = tiny_config().to_json() | {"flip_test": True, "validation_images": None, "extra": {}}
    stem = saved(tmp_path, {"task": "grasp", "model_config": model, "train": {"epochs": 3}})
    config = checkpoint_config(stem)[1]
    assert config.eval.flip_test and config.train.validation_images is None and config.train.epochs == 3


@pytest.mark.parametrize(("info", "words"), [
    ({"task": "rocket", "config": {}}, "unknown task 'rocket'"),
    ({"config": {}}, "names no task"),
    ({"task": "grasp"}, "records no run config"),
    ({"task": "grasp", "config": {"model": {"use_k": "yes"}}}, "model.use_k"),
])
def test_unusable_checkpoints_are_one_clear_error(tmp_path: Path, info: dict, words: str):
    stem = saved(tmp_path, info)
    with pytest.raises(CheckpointError, match=words):
        load(stem)


def test_checkpoint_json_that_is_not_an_object(tmp_path: Path):
    stem = saved(tmp_path, {})
    (tmp_path / "ckpt.json").write_text(json.dumps([1, 2]))
    with pytest.raises(CheckpointError, match="not a JSON object"):
        load(stem)
    (tmp_path / "ckpt.json").write_bytes(b"\xff\xfe{")
    with pytest.raises(CheckpointError, match="UTF-8"):
        load(stem)


@pytest.mark.skipif(not DEFAULT_GRASP_WEIGHTS["oracle"].with_suffix(".json").exists(), reason="no committed weights")
def test_committed_weights_load_with_their_evaluation_settings():
    kgpn, e2e = load(DEFAULT_GRASP_WEIGHTS["oracle"]), load(DEFAULT_GRASP_WEIGHTS["end2end"])
    assert kgpn.config.model.use_k and kgpn.config.eval.flip_test
    assert not e2e.config.model.use_k and not e2e.config.eval.flip_test


@pytest.mark.parametrize("encoder", ["bert", "transformer"])
def test_committed_grounding_weights_load_with_their_chosen_threshold(encoder: str):
    from hitlgrasp.paths import DEFAULT_GROUNDING_WEIGHTS

    stem = DEFAULT_GROUNDING_WEIGHTS[encoder]
    if not stem.with_suffix(".json").exists():
        pytest.skip("no committed grounding weights")
    loaded = load(stem)
    assert loaded.spec.name == "grounding" and loaded.config.model.encoder == encoder
    assert 0 < loaded.config.eval.threshold < 1
