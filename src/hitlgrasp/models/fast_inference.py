"""Inference copies of convolutional networks for the CPU: batch norm folded into the convolutions before it
and the channels-last layout, which oneDNN ran 1.3 to 1.9 times as fast as the network as it trains (timed
alone on a 2-core AVX2 machine; less inside the whole pipeline), with the same outputs up to float rounding.

A :class:`FastInference` holds no weights of its own that a checkpoint would see (it is not a submodule),
and rebuilds its copy whenever a weight or buffer of the network it follows has changed (a loaded
checkpoint, a training step, a move to another device or dtype).
"""

from __future__ import annotations

import copy
from collections.abc import Iterable
from typing import Any

import torch
from torch import Tensor, nn
from torch.fx.experimental.optimization import fuse
from torch.fx.proxy import TraceError


def weights_state(tensors: Iterable[Tensor]) -> tuple:
    """What says that a copy made from ``tensors`` is out of date: each one's storage, in-place version, dtype
    and device. A tensor made under ``torch.inference_mode`` (weights first loaded inside it) keeps no
    version and cannot be changed in place outside it, so it counts as version 0."""
    return tuple((t.data_ptr(), 0 if t.is_inference() else t._version, t.dtype, t.device) for t in tensors)


def contiguous(out: Any) -> Any:
    """``out`` (a tensor, or a dict, list or tuple of them) in the default memory layout, as callers of the
    network expect it."""
    if isinstance(out, Tensor):
        return out.contiguous()
    if isinstance(out, dict):
        return type(out)((k, contiguous(v)) for k, v in out.items())
    if isinstance(out, (list, tuple)):
        return type(out)(contiguous(v) for v in out)
    return out


def inference_copy(network: nn.Module) -> nn.Module:
    """An eval-mode copy of ``network`` with every convolution-then-batch-norm pair folded into one
    convolution (torch.fx's pattern fusion), in channels-last layout."""
    folded = fuse(copy.deepcopy(network).eval(), inplace=True)
    return folded.to(memory_format=torch.channels_last).eval()


class FastInference:
    """Runs ``network`` in training mode, and its :func:`inference_copy` in eval mode."""

    def __init__(self, network: nn.Module):
        self.network = network
        self._copy: tuple[tuple, nn.Module] | None = None

    def _state(self) -> tuple:
        return weights_state((*self.network.parameters(), *self.network.buffers()))

    def __call__(self, x: Tensor) -> Any:
        if self.network.training or (torch.is_grad_enabled() and (
                x.requires_grad or any(p.requires_grad for p in self.network.parameters()))):
            return self.network(x)  # gradients flow through the network's own weights
        state = self._state()
        if self._copy is None or self._copy[0] != state:
            self._copy = (state, _copy_or_none(self.network))
        if self._copy[1] is None:  # a network torch.fx cannot trace runs as it is
            return self.network(x)
        return contiguous(self._copy[1](x.contiguous(memory_format=torch.channels_last)))


def _copy_or_none(network: nn.Module) -> nn.Module | None:
    try:
        return inference_copy(network)
    except (TraceError, TypeError, RuntimeError):  # e.g. control flow on the values of a tensor
        return None
