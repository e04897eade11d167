import torch

from hitlgrasp.models.box_geometry import relative_geometry
from hitlgrasp.models.scene_graph.model import all_pairs, pair_geometry


def test_left_and_right_have_opposite_signs_and_overlap_is_shared():
    left, right = torch.tensor([0.0, 0.0, 0.2, 0.2]), torch.tensor([0.1, 0.0, 0.3, 0.2])
    ab, ba = relative_geometry(left, right), relative_geometry(right, left)
    assert ab[0] > 0 > ba[0]
    assert torch.isclose(ab[4], ba[4]) and torch.isclose(ab[4], torch.tensor(1 / 3))


def test_batched_pairs_agree_with_the_scene_graphs_flat_pairs():
    boxes = torch.tensor([[0.0, 0.0, 0.2, 0.3], [0.5, 0.1, 0.9, 0.4], [0.1, 0.2, 0.4, 0.8]])
    subjects, objects = all_pairs(3)
    flat = pair_geometry(boxes, subjects, objects)
    grid = relative_geometry(boxes[:, None, :], boxes[None, :, :])
    assert torch.allclose(grid[subjects, objects], flat)
