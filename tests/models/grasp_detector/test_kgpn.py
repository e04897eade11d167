import torch

from hitlgrasp.models.grasp_detector.kgpn import knowledge_map, tiou
from hitlgrasp.models.grasp_detector.model import GraspDetector
from tiny import tiny_config


def test_tiou_inside_outside_half():
    k = torch.tensor([0.0, 0.0, 100.0, 100.0])
    boxes = torch.tensor([[10.0, 10.0, 30.0, 20.0], [200.0, 10.0, 220.0, 20.0], [90.0, 40.0, 110.0, 50.0]])
    values = tiou(boxes, torch.zeros(3), k)
    assert values[0] == 1.0 and values[1] == 0.0
    assert 0.4 < values[2] < 0.6


def test_tiou_uses_the_grasp_rotation():
    # a vertical grasp of a pen standing up in the image: its unrotated box sticks out of k
    k = torch.tensor([45.0, 0.0, 55.0, 100.0])
    box = torch.tensor([[30.0, 47.0, 70.0, 53.0]])  # w=40 opening, h=6
    assert tiou(box, torch.tensor([0.0]), k) < 0.5
    assert tiou(box, torch.tensor([90.0]), k) == 1.0


def test_knowledge_map_marks_k():
    maps = knowledge_map([torch.tensor([0.0, 0.0, 16.0, 16.0]), None], 4, 4, 8, (32, 32), torch.device("cpu"))
    assert maps.shape == (2, 6, 4, 4)
    assert maps[0, 0, :2, :2].eq(1).all() and maps[0, 0, 3, 3] == 0
    assert maps[1].abs().sum() == 0


def test_rpn_labels_follow_algorithm_1():
    model = GraspDetector(tiny_config())
    rpn = model.rpn
    anchors = [torch.tensor([[10.0, 10.0, 30.0, 16.0], [60.0, 10.0, 80.0, 16.0]])]
    target = {"boxes": anchors[0].clone(), "angles": torch.zeros(2)}
    labels, _ = rpn.assign_targets_to_anchors(anchors, [target])
    assert labels[0].tolist() == [1.0, 1.0]  # End2End: every ground-truth grasp
    target["k"] = torch.tensor([0.0, 0.0, 40.0, 40.0])
    labels, _ = rpn.assign_targets_to_anchors(anchors, [target])
    assert labels[0].tolist() == [1.0, 0.0]  # K-GPN: the grasp outside k becomes a negative


def test_fusion_split_into_the_images_part_and_ks_part_is_the_same_map():
    from hitlgrasp.models.grasp_detector.kgpn import KnowledgeFusion

    torch.manual_seed(0)
    z = torch.randn(2, 8, 5, 6)
    k = [torch.tensor([8.0, 4.0, 40.0, 30.0]), None]
    for use_k in (True, False):
        fusion = KnowledgeFusion(8, use_k)
        whole = fusion(z, k, 8, (48, 40))
        split = fusion.with_k(fusion.visual_part(z), k, 8, (48, 40))
        assert torch.allclose(whole, split, atol=1e-5)
        assert whole.abs().sum() > 0
