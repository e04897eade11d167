"""One scene's small operations on one thread, for inference.

Beam search over one image's regions, BERT and the grounding head on one sentence, a scene graph of some
twenty nodes: each is hundreds of small operations (an 8 x 256 by 256 x 768 product, a scatter over a few
hundred edges) that cost more to hand out to threads than to compute. Timed step by step on a 2-core machine,
in turn (docs/table1.md, thirty-fifth session), one thread ran the captioner in 14.8 ms against 31.4 with two,
the grounding of one sentence in 8.4 against 13.5 and the three scene graphs in 6.5 against 21.5, while the
convolutional encoders (region detector, grasp backbone) ran faster on both. So the pipelines run those steps
inside :func:`few_threads`, which sets torch's thread count for the block and gives it back after; batched
work (evaluation, training) keeps every thread.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import torch

SMALL_WORK_THREADS = 1
_enabled = True


def use_few_threads(on: bool) -> None:
    """Run the small steps on :data:`SMALL_WORK_THREADS` (the default) or on every thread (to compare)."""
    global _enabled
    _enabled = on


@contextmanager
def few_threads() -> Iterator[None]:
    """The block on at most :data:`SMALL_WORK_THREADS` threads; the count as it was afterwards."""
    before = torch.get_num_threads()
    if not _enabled or before <= SMALL_WORK_THREADS:
        yield
        return
    torch.set_num_threads(SMALL_WORK_THREADS)
    try:
        yield
    finally:
        torch.set_num_threads(before)
