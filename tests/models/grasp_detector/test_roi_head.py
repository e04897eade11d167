import torch

from hitlgrasp.models.grasp_detector.backbone import MlpC5
from hitlgrasp.models.grasp_detector.roi_head import GraspRoIHead
from tiny import tiny_config, tiny_kgpn_step


def _head(**overrides) -> GraspRoIHead:
    cfg = tiny_config(**overrides)
    return GraspRoIHead(MlpC5(8, cfg.roi_size, cfg.head_dim), 8, 8, cfg)


def test_hard_negatives_are_the_best_scoring_ones_then_random():
    head = _head(roi_negatives=5, roi_hard_negatives=2)
    negatives = torch.arange(10, 20)
    scores = torch.zeros(20)
    scores[[13, 17]] = 1.0
    picked = head._pick_negatives(negatives, scores, torch.Generator().manual_seed(0))
    assert picked[:2].tolist() == [13, 17] or picked[:2].tolist() == [17, 13]
    assert len(picked) == 5 and len(set(picked.tolist())) == 5 and set(picked.tolist()) <= set(negatives.tolist())


def test_without_hard_negatives_the_pick_ignores_scores():
    head = _head(roi_negatives=5)
    negatives = torch.arange(10)
    a = head._pick_negatives(negatives, torch.rand(10), torch.Generator().manual_seed(0))
    b = head._pick_negatives(negatives, None, torch.Generator().manual_seed(0))
    assert a.tolist() == b.tolist()


def test_training_with_hard_negatives_backpropagates():
    model, _ = tiny_kgpn_step(roi_hard_negatives=8)
    assert model.roi_head.orientation.weight.grad is not None
