import torch
import torch.nn.functional as F

from hitlgrasp.models.darknet import build_visual, cut_to_input, feature_cells


def test_feature_cells_are_the_maps_the_encoder_gives_and_padding_is_cut_off():
    torch.manual_seed(0)
    encoder = build_visual("compact", (4, 4, 8, 8, 8), pyramid=8).eval()
    image = torch.randn(1, 3, 60, 75)
    with torch.no_grad():
        own = encoder(image)
        padded = encoder(F.pad(image, (0, 96 - 75, 0, 64 - 60)))
    cut = cut_to_input(padded, own.keys(), 60, 75)
    for stride, value in own.items():
        assert value.shape[2:] == feature_cells(60, 75, stride) == cut[stride].shape[2:]
    assert feature_cells(240, 320, 16) == (15, 20) and feature_cells(240, 320, 32) == (8, 10)
