"""Data-parallel training under ``torchrun`` (gloo on CPU); a single process needs nothing."""

from __future__ import annotations

import os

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


def barrier() -> None:
    if dist.is_initialized():
        dist.barrier()


def teardown() -> None:
    if dist.is_initialized():
        dist.destroy_process_group()
