"""Every shipped config parses strictly into its task's run config, and the model builds."""

import pytest

from hitlgrasp.config import load_run_config
from hitlgrasp.models.grasp_detector import GraspDetector, GraspRunConfig
from hitlgrasp.paths import CONFIGS
from hitlgrasp.registry import get_task, tasks

# run configs are named after their task (configs/ask.json is the asking robot's operating point)
FILES = sorted(p for p in CONFIGS.rglob("*.json") if p.stem.split("_")[0] in tasks())
# the issues' training budgets on 2 cores (the detector and the captioner share 75 minutes; the occlusion reader, a
# pilot for the asking robot, keeps within the scene graph's)
BUDGET_MINUTES = {"grasp": 60, "grounding": 45, "detector": 45, "captioner": 35, "scenegraph": 30, "occlusion": 30}


def test_configs_are_found():
    assert {p.stem for p in FILES} >= {"grasp_kgpn", "grasp_end2end", "grounding_bert", "grounding_transformer"}


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.stem)
def test_config_parses_strictly_for_its_task(path):
    task = path.stem.split("_")[0]
    config = load_run_config(get_task(task).config_class, path)
    assert config.train.max_minutes and config.train.max_minutes <= BUDGET_MINUTES[task]
    if task == "grasp":
        GraspDetector(config.model)


def test_pilot_overrides_in_the_docs_apply():
    """docs/grasp_detector.md reruns the pilots as overrides of the committed config."""
    pilot = ["model.context_layers=1", "eval.flip_test=false", "train.validation_images=100", "train.epochs=1",
             "train.max_minutes=14", "model.channels=[24, 48, 96]", "model.object_context=0"]
    config = load_run_config(GraspRunConfig, CONFIGS / "grasp_kgpn.json", pilot)
    assert config.model.channels == (24, 48, 96) and config.model.object_context == 0
    assert not config.eval.flip_test and config.train.epochs == 1


def test_the_committed_asking_point_names_scene_graph_files_that_load():
    from hitlgrasp.commands.experiment import ASK_CONFIG, default_ask_policy
    from hitlgrasp.paths import WEIGHTS
    from hitlgrasp.registry import load

    policy = default_ask_policy()
    assert ASK_CONFIG.exists() and policy.threshold > 0  # read from the file, not the never-asking fallback
    for name in policy.graphs:
        assert load(WEIGHTS / name).spec.name == "scenegraph"
