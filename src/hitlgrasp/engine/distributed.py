"""Data-parallel training under ``torchrun`` (gloo on CPU); a single process needs nothing."""

from __future__ import annotations

import os

import torch
import torch.distributed as dist


def world_size() -> int:
    return int(os.environ.get("WORLD_SIZE", "1"))


def rank() -> int:
    return int(os.environ.get("RANK", "0"))


def is_main() -> bool:
    return rank() == 0


def setup() -> None:
    if world_size() > 1 and not dist.is_initialized():
        dist.init_process_group("gloo")


def max_across(value: float) -> float:
    """The largest ``value`` over all processes: one clock for every rank, so that they agree on the
    learning rate and on when the time budget ends (a rank that stopped alone would hang the others)."""
    if not dist.is_initialized():
        return value
    tensor = torch.tensor([value], dtype=torch.float64)
    dist.all_reduce(tensor, op=dist.ReduceOp.MAX)
    return float(tensor.item())


def barrier() -> None:
    if dist.is_initialized():
        dist.barrier()


def teardown() -> None:
    if dist.is_initialized():
        dist.destroy_process_group()
