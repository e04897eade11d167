import torch

from hitlgrasp.data.grounding_dataset import Query
from hitlgrasp.models.grounding.training import subject_fits


def test_subject_fits_marks_regions_and_own_boxes_that_overlap_the_subject():
    boxes = {0: torch.tensor([0.0, 0.0, 10.0, 10.0]), 3: torch.tensor([20.0, 20.0, 30.0, 30.0])}
    queries = [Query("the first", 0), Query("the other", 3), Query("a ghost", None)]
    regions = torch.tensor([[0.0, 0.0, 10.0, 9.0], [21.0, 21.0, 30.0, 30.0], [0.0, 0.0, 30.0, 30.0]])
    own = torch.tensor([[0.0, 0.0, 10.0, 10.0], [0.0, 0.0, 10.0, 10.0], [20.0, 20.0, 30.0, 30.0]])
    region_fit, own_fit = subject_fits(queries, boxes, regions, own, 0.5)
    assert region_fit.tolist() == [[True, False, False], [False, True, False], [False, False, False]]
    assert own_fit == [True, False, False]  # an absent sentence fits nothing, not even a box at (0, 0)


def test_subject_fits_with_no_regions():
    region_fit, own_fit = subject_fits([Query("x", 0)], {0: torch.tensor([0.0, 0.0, 4.0, 4.0])},
                                       torch.zeros(0, 4), torch.tensor([[0.0, 0.0, 4.0, 4.0]]), 0.5)
    assert region_fit.shape == (1, 0) and own_fit == [True]
