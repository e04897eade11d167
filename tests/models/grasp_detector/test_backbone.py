import pytest
import torch

from hitlgrasp.models.grasp_detector.backbone import CompactC4


def far_pixel_effect(channels: tuple[int, ...]) -> float:
    """How much the feature cell at the image's left edge moves when a pixel 64 px to its right changes."""
    torch.manual_seed(0)
    net = CompactC4(channels).eval()
    image = torch.rand(1, 3, 64, 160)
    changed = image.clone()
    changed[:, :, 32, 76] += 5.0
    with torch.no_grad():
        a, b = net(image), net(changed)
    assert a.shape == (1, channels[2], 8, 20)  # stride 8 either way
    return float((a[..., 4, 1] - b[..., 4, 1]).abs().max())


def test_context_stage_widens_what_a_cell_sees():
    assert far_pixel_effect((8, 8, 16)) == 0.0
    assert far_pixel_effect((8, 8, 16, 32)) > 0.0


def test_compact_backbone_rejects_other_channel_counts():
    with pytest.raises(ValueError, match="3 or 4"):
        CompactC4((8, 16))
