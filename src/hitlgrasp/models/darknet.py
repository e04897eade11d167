"""Darknet-style visual encoders with outputs at strides 8, 16 and 32 (YOLOv3's three scales)."""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Iterable

from torch import Tensor, nn
from torchvision.ops import FeaturePyramidNetwork


def conv_bn(cin: int, cout: int, kernel: int, stride: int = 1) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(cin, cout, kernel, stride, kernel // 2, bias=False), nn.BatchNorm2d(cout),
                         nn.LeakyReLU(0.1, inplace=True))


def feature_cells(height: int, width: int, stride: int) -> tuple[int, int]:
    """Rows and columns of the map at ``stride`` for a ``height`` x ``width`` input: each stride-2
    convolution (kernel 3, padding 1) halves the size, rounding up."""
    for _ in range(stride.bit_length() - 1):
        height, width = (height + 1) // 2, (width + 1) // 2
    return height, width


def cut_to_input(pyramid: dict[int, Tensor], strides: Iterable[int], height: int, width: int
                 ) -> dict[int, Tensor]:
    """Each stride's map of an input padded below and right, cut to the cells of the unpadded
    ``height`` x ``width`` input (what the region detector's padding adds, taken off again)."""
    cut = {}
    for stride in strides:
        rows, columns = feature_cells(height, width, stride)
        cut[stride] = pyramid[stride][:, :, :rows, :columns]
    return cut


class Residual(nn.Module):
    """Darknet's residual block: 1x1 halving the channels, 3x3 restoring them, plus the input."""

    def __init__(self, channels: int):
        super().__init__()
        self.body = nn.Sequential(conv_bn(channels, channels // 2, 1), conv_bn(channels // 2, channels, 3))

    def forward(self, x: Tensor) -> Tensor:
        return x + self.body(x)


class Darknet(nn.Module):
    """A stem, then five stride-2 stages of residual blocks; returns {stride: feature} for 8, 16, 32.
    ``blocks`` (1, 1, 1, 1, 1) with narrow ``channels`` is the compact CPU default; (1, 2, 8, 8, 4) with
    (64, 128, 256, 512, 1024) is Darknet-53."""

    def __init__(self, channels: tuple[int, ...], blocks: tuple[int, ...], stem: int):
        super().__init__()
        self.stem = conv_bn(3, stem, 3)
        stages, cin = [], stem
        for cout, count in zip(channels, blocks):
            stages.append(nn.Sequential(conv_bn(cin, cout, 3, 2), *[Residual(cout) for _ in range(count)]))
            cin = cout
        self.stages = nn.ModuleList(stages)
        self.out_channels = {8: channels[2], 16: channels[3], 32: channels[4]}

    def forward(self, x: Tensor) -> dict[int, Tensor]:
        x = self.stem(x)
        out = {}
        for i, stage in enumerate(self.stages):
            x = stage(x)
            stride = 2 ** (i + 1)
            if stride in self.out_channels:
                out[stride] = x
        return out


class PyramidDarknet(nn.Module):
    """A Darknet with YOLOv3's top-down path (torchvision's feature pyramid): the stride-8 cells, where the
    small objects are, also see what the coarser strides saw around them."""

    def __init__(self, body: Darknet, channels: int):
        super().__init__()
        self.body = body
        strides = sorted(body.out_channels)
        self.fpn = FeaturePyramidNetwork([body.out_channels[s] for s in strides], channels)
        self.out_channels = dict.fromkeys(strides, channels)

    def forward(self, x: Tensor) -> dict[int, Tensor]:
        feats = self.body(x)
        pyramid = self.fpn(OrderedDict((str(s), feats[s]) for s in sorted(feats)))
        return {int(k): v for k, v in pyramid.items()}


def build_visual(kind: str, channels: tuple[int, ...], blocks: tuple[int, ...] = (1, 1, 1, 1, 1),
                 pyramid: int = 0) -> nn.Module:
    """``pyramid`` > 0 adds the top-down path with that many channels per stride."""
    if kind == "darknet53":
        body = Darknet((64, 128, 256, 512, 1024), (1, 2, 8, 8, 4), 32)
    else:
        body = Darknet(tuple(channels), tuple(blocks), max(8, channels[0] // 2))
    return PyramidDarknet(body, pyramid) if pyramid else body
