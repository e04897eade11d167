from collections import OrderedDict

import torch
from torchvision.ops import MultiScaleRoIAlign
from torchvision.ops import roi_align as torchvision_roi_align

from hitlgrasp.models import threaded_roi_align
from hitlgrasp.models.threaded_roi_align import ThreadedMultiScaleRoIAlign, as_rois, roi_align


def _boxes(count: int, size: float, seed: int = 0) -> torch.Tensor:
    corners = torch.rand(count, 2, 2, generator=torch.Generator().manual_seed(seed)) * size
    return torch.cat([corners.amin(1), corners.amax(1) + 1.0], 1)


def test_boxes_spread_over_threads_pool_as_one_call_does(two_threads):
    features = torch.randn(2, 8, 20, 24)
    boxes = [_boxes(37, 90.0, 0), _boxes(5, 90.0, 1)]
    expected = torchvision_roi_align(features, boxes, (5, 5), 0.25, 2, True)
    with torch.inference_mode():
        assert threaded_roi_align._threads_for(features, 42) == 2
        threaded = roi_align(features, boxes, (5, 5), 0.25, 2, True)
        threaded_roi_align.use_threads(False)
        try:
            assert threaded_roi_align._threads_for(features, 42) == 1
        finally:
            threaded_roi_align.use_threads(True)
    assert torch.equal(threaded, expected)
    assert torch.equal(roi_align(features, as_rois(boxes), (5, 5), 0.25, 2, True), expected)


def test_gradients_take_torchvision_call_and_still_flow(two_threads):
    features = torch.randn(1, 4, 16, 16, requires_grad=True)
    roi_align(features, [_boxes(40, 60.0)], 3, 0.25, 2).sum().backward()
    assert features.grad is not None and features.grad.abs().sum() > 0


def test_pyramid_pooling_of_one_image_matches_torchvision(two_threads):
    levels = OrderedDict((str(i), torch.randn(1, 6, 64 // 2 ** i, 80 // 2 ** i)) for i in range(3))
    boxes = [torch.cat([_boxes(30, 60.0), _boxes(30, 300.0, 2)])]  # small boxes and large: several levels
    mine, theirs = ThreadedMultiScaleRoIAlign(list(levels), 7, 2), MultiScaleRoIAlign(list(levels), 7, 2)
    with torch.no_grad():
        first = mine(levels, boxes, [(256, 320)])  # sets the scales up
        expected = theirs(levels, boxes, [(256, 320)])
        assert torch.equal(first, expected)
        assert torch.equal(mine(levels, boxes, [(256, 320)]), expected)
