"""Matrix products from packed half-precision weights (fbgemm), for inference on x86 CPUs.

A CPU's small matrix products (one sentence's dozen tokens, one image's beams) are bound by reading the
weights, not by arithmetic, and MKL lays the weight matrix out again on every call. fbgemm keeps a packed
half-precision copy instead and multiplies in single precision: half the bytes to read, already laid out.
Outputs move by the weights' rounding, about 1e-3 of their size.
"""

from __future__ import annotations

from functools import cache
from typing import Any

import torch
from torch import Tensor


@cache
def available() -> bool:
    """Whether this PyTorch build has fbgemm's half-precision product (x86 CPUs; not ARM's): the product is
    fbgemm's alone, so the build must list fbgemm among its quantized engines."""
    return "fbgemm" in torch.backends.quantized.supported_engines


def pack(weight: Tensor, bias: Tensor | None = None) -> Any:
    """``F.linear``'s weight (out, in) and bias as fbgemm's packed half-precision matrix (a copy)."""
    with torch.no_grad():
        return torch.ops.quantized.linear_prepack_fp16(weight.detach().float().contiguous(),
                                                       None if bias is None else bias.detach().float())


def linear(x: Tensor, packed: Any) -> Tensor:
    """``F.linear(x, weight, bias)`` from :func:`pack`'s matrix, for an ``x`` of any leading shape."""
    return torch.ops.quantized.linear_dynamic_fp16(x, packed)
