"""Backbones giving a C4 feature map and a C5 head per region of interest.

``compact`` is sized for a laptop CPU (stride 8); ``resnet50``/``resnet101`` are
the paper's C4/C5 split (stride 16) for users with GPUs. All start from random
weights unless a local weights file is given.
"""

from __future__ import annotations

from pathlib import Path

import torch
import torch.nn.functional as F
from safetensors.torch import load_file
from torch import nn
from torchvision.models import resnet50, resnet101
from torchvision.models.resnet import BasicBlock


def conv_bn(cin: int, cout: int, stride: int) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(cin, cout, 3, stride, 1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class CompactC4(nn.Module):
    """Three stride-2 stages and a residual block: a stride-8 map for 320x240 images in tens of ms on a CPU.

    A fourth channel count adds a stride-16 context stage whose output is upsampled and added back,
    so that each stride-8 cell also sees most of the object it lies on (which part of it is graspable
    depends on what the object is, not on the few pixels under the grasp).
    """

    def __init__(self, channels: tuple[int, ...]):
        super().__init__()
        if len(channels) not in (3, 4):
            raise ValueError(f"compact backbone takes 3 or 4 channel counts, got {channels}")
        c1, c2, c3 = channels[:3]
        self.body = nn.Sequential(conv_bn(3, c1, 2), conv_bn(c1, c2, 2), conv_bn(c2, c2, 1), conv_bn(c2, c3, 2),
                                  BasicBlock(c3, c3))
        self.context = ContextStage(c3, channels[3]) if len(channels) == 4 else None
        self.out_channels = c3
        self.stride = 8

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        z = self.body(x)
        return self.context(z) if self.context is not None else z


class ContextStage(nn.Module):
    """Stride-16 residual blocks, upsampled and added to the stride-8 map (a one-level top-down path)."""

    def __init__(self, channels: int, wide: int):
        super().__init__()
        down = nn.Sequential(nn.Conv2d(channels, wide, 1, 2, bias=False), nn.BatchNorm2d(wide))
        self.blocks = nn.Sequential(BasicBlock(channels, wide, stride=2, downsample=down), BasicBlock(wide, wide))
        self.lateral = nn.Conv2d(wide, channels, 1)

    def forward(self, z: torch.Tensor) -> torch.Tensor:
        context = self.lateral(self.blocks(z))
        return z + F.interpolate(context, size=z.shape[2:], mode="bilinear", align_corners=False)


class MlpC5(nn.Module):
    """Compact C5 head: two fully connected layers over the pooled region."""

    def __init__(self, in_channels: int, roi_size: int, dim: int):
        super().__init__()
        self.layers = nn.Sequential(nn.Flatten(), nn.Linear(in_channels * roi_size * roi_size, dim),
                                    nn.ReLU(inplace=True), nn.Linear(dim, dim), nn.ReLU(inplace=True))
        self.out_dim = dim

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.layers(x)


class ResNetC5(nn.Module):
    """ResNet layer4 over each region, then global average pooling (paper: 2048-d vectors)."""

    def __init__(self, layer4: nn.Module, out_dim: int):
        super().__init__()
        self.layer4 = layer4
        self.pool = nn.AdaptiveAvgPool2d(1)
        self.out_dim = out_dim

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.pool(self.layer4(x)).flatten(1)


class ResNetC4(nn.Module):
    def __init__(self, net: nn.Module):
        super().__init__()
        self.body = nn.Sequential(net.conv1, net.bn1, net.relu, net.maxpool, net.layer1, net.layer2, net.layer3)
        self.out_channels = 1024
        self.stride = 16

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.body(x)


def load_local_weights(module: nn.Module, path: str) -> None:
    """Weights from a local safetensors or torch file (never downloaded)."""
    file = Path(path)
    if not file.exists():
        raise FileNotFoundError(f"backbone weights file not found: {file}")
    state = load_file(str(file)) if file.suffix == ".safetensors" else torch.load(file, weights_only=True)
    module.load_state_dict(state, strict=False)


def build_backbone(name: str, channels: tuple[int, ...], roi_size: int, head_dim: int,
                   weights: str | None = None) -> tuple[nn.Module, nn.Module]:
    """(C4 feature extractor, C5 region head over C4-sized regions)."""
    if name == "compact":
        c4 = CompactC4(channels)
        if weights:
            load_local_weights(c4, weights)
        return c4, MlpC5(c4.out_channels, roi_size, head_dim)
    if name in ("resnet50", "resnet101"):
        net = (resnet50 if name == "resnet50" else resnet101)(weights=None)
        if weights:
            load_local_weights(net, weights)
        return ResNetC4(net), ResNetC5(net.layer4, 2048)
    raise ValueError(f"unknown backbone {name!r}; choose compact, resnet50 or resnet101")
