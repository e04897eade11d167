"""RoIAlign spread over the CPU's threads, for inference.

torchvision's CPU RoIAlign runs on one thread whatever ``torch.get_num_threads()`` allows, and in a scene it
pools hundreds of boxes: the region detector's 150 proposals and its crops, K-GPN's 100 proposals. Each box
is pooled independently of the others, so the boxes are split into one chunk per thread and pooled side by
side (torchvision's op releases Python's lock); the values are the ones a single call gives, in the same
order. Gradients, GPUs, one thread or a few boxes take torchvision's call as it is.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from functools import cache

import torch
from torch import Tensor
from torchvision.ops import MultiScaleRoIAlign
from torchvision.ops import roi_align as torchvision_roi_align

MIN_BOXES_PER_THREAD = 8  # below this a thread costs more to wake than it saves
_enabled = True


def use_threads(on: bool) -> None:
    """Spread the boxes over the threads (the default) or pool them with torchvision's one call (to compare)."""
    global _enabled
    _enabled = on


@cache
def _workers(count: int) -> ThreadPoolExecutor:
    return ThreadPoolExecutor(count, thread_name_prefix="roi_align")


def _threads_for(features: Tensor, boxes: int) -> int:
    """How many threads to pool ``boxes`` boxes of ``features`` with (1: torchvision's call as it is)."""
    if not _enabled or features.device.type != "cpu" or (torch.is_grad_enabled() and features.requires_grad):
        return 1
    return max(1, min(torch.get_num_threads(), boxes // MIN_BOXES_PER_THREAD))


def in_threads(pool: Callable[[Tensor], Tensor], rows: Tensor, threads: int) -> Tensor:
    """``pool(rows)`` computed as ``threads`` chunks of rows side by side, concatenated in order; each worker
    runs under the caller's grad and inference modes, which are per thread."""
    if threads <= 1:
        return pool(rows)
    grad, inference = torch.is_grad_enabled(), torch.is_inference_mode_enabled()

    def run(chunk: Tensor) -> Tensor:
        with torch.inference_mode(inference), torch.set_grad_enabled(grad):
            return pool(chunk)

    first, *rest = rows.tensor_split(threads)
    pending = [_workers(threads - 1).submit(run, chunk) for chunk in rest]
    return torch.cat([pool(first), *(p.result() for p in pending)])


def as_rois(boxes: Tensor | list[Tensor]) -> Tensor:
    """torchvision's (K, 5) rois (image index, x1, y1, x2, y2) from one (N_b, 4) tensor per image, or as given."""
    if isinstance(boxes, Tensor):
        return boxes
    index = [torch.full((len(b), 1), i, dtype=b.dtype, device=b.device) for i, b in enumerate(boxes)]
    return torch.cat([torch.cat(index), torch.cat(boxes)], 1)


def roi_align(features: Tensor, boxes: Tensor | list[Tensor], output_size: int | tuple[int, int],
              spatial_scale: float = 1.0, sampling_ratio: int = -1, aligned: bool = False) -> Tensor:
    """``torchvision.ops.roi_align``, the boxes spread over the CPU's threads."""
    rois = as_rois(boxes)

    def pool(chunk: Tensor) -> Tensor:
        return torchvision_roi_align(features, chunk, output_size, spatial_scale, sampling_ratio, aligned)

    return in_threads(pool, rois, _threads_for(features, len(rois)))


class ThreadedMultiScaleRoIAlign(MultiScaleRoIAlign):
    """torchvision's ``MultiScaleRoIAlign`` (no weights, the same outputs) with one image's boxes spread over
    the CPU's threads; each box's pyramid level depends on that box alone."""

    def forward(self, x: dict[str, Tensor], boxes: list[Tensor], image_shapes: list[tuple[int, int]]) -> Tensor:
        features = x[self.featmap_names[0]]
        if len(boxes) != 1 or self.scales is None:  # the first call sets the scales up, once
            return super().forward(x, boxes, image_shapes)

        def pool(chunk: Tensor) -> Tensor:
            return MultiScaleRoIAlign.forward(self, x, [chunk], image_shapes)

        return in_threads(pool, boxes[0], _threads_for(features, len(boxes[0])))
