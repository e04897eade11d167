import json

import pytest
import torch

from hitlgrasp.data.grasp_dataset import GraspDataset
from hitlgrasp.evaluation.grasp_eval import k_following
from hitlgrasp.models.grasp_detector import GraspDetector, GraspDetectorConfig
from hitlgrasp.paths import DEFAULT_GRASP_WEIGHTS
from hitlgrasp.registry import load_model
from tiny import SAMPLE_SIM, tiny_config


@pytest.fixture(scope="module")
def samples():
    cfg = tiny_config()
    return [GraspDataset(SAMPLE_SIM, None, cfg.width, cfg.height)[i] for i in range(2)]


@pytest.mark.parametrize("use_k", [True, False])
def test_loss_terms_are_finite_and_backpropagate(samples, use_k):
    torch.manual_seed(0)
    model = GraspDetector(tiny_config(use_k=use_k, surface_head=use_k))
    images = torch.stack([s.image for s in samples])
    ks = [s.object_boxes[0] for s in samples] if use_k else None
    losses = model(images, [s.targets for s in samples], ks, torch.Generator().manual_seed(0))
    expected = {"loss_proposal_cls", "loss_proposal_box", "loss_orientation", "loss_grasp_box"}
    assert expected <= set(losses) and ("loss_surface" in losses) == use_k
    total = sum(losses.values())
    assert torch.isfinite(total)
    total.backward()
    assert all(p.grad is not None for p in model.c4.parameters())


def test_predictions_are_ranked_structures(samples):
    model = GraspDetector(tiny_config()).eval()
    out = model.predict(samples[0].image[None], [samples[0].object_boxes[0]], top=5)
    assert len(out) == 1 and 0 < len(out[0]) <= 5
    scores = [p.score for p in out[0]]
    assert scores == sorted(scores, reverse=True)
    assert all(p.score == pytest.approx((p.grasp_conf + p.surface_conf) / 2) for p in out[0])


def test_k_is_wired_into_the_proposals(samples):
    torch.manual_seed(0)
    model = GraspDetector(tiny_config()).eval()
    image = samples[0].image[None]
    a = model.predict(image, [torch.tensor([0.0, 0.0, 30.0, 30.0])])[0]
    b = model.predict(image, [torch.tensor([60.0, 40.0, 95.0, 71.0])])[0]
    assert [p.grasp for p in a] != [p.grasp for p in b]


def test_config_json_round_trip_and_unknown_key():
    cfg = tiny_config()
    assert GraspDetectorConfig.model_validate_json(json.dumps(cfg.to_json())) == cfg
    with pytest.raises(ValueError, match="colour"):
        GraspDetectorConfig.model_validate_json('{"colour": 1}')


@pytest.mark.skipif(not DEFAULT_GRASP_WEIGHTS["oracle"].with_suffix(".json").exists(),
                    reason="no committed K-GPN weights yet")
def test_committed_kgpn_follows_k_between_objects():
    """Changing k moves the top grasps to the other object (the trained, committed model)."""
    model = load_model(DEFAULT_GRASP_WEIGHTS["oracle"])
    data = GraspDataset(SAMPLE_SIM, None, model.config.width, model.config.height)
    followed, tried = k_following(model, (data[i] for i in range(len(data))))
    assert tried >= 4
    assert followed / tried >= 0.8
