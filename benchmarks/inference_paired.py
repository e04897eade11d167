"""What the inference-only speed-ups save when explaining an image, timed in pairs to cancel the machine's drift.

    .venv/bin/python benchmarks/inference_paired.py --data data/sim [--split test] [--limit 100] [--rounds 3]

This machine's speed drifts by 20% and more within an hour (docs/table1.md#speed), more than these
changes save, so runs one after the other cannot compare them. Here every image is explained twice in a
row, once with the default inference (the captioner's half-precision beam search, half_decoding.py;
RoIAlign spread over the threads, threaded_roi_align.py) and once without either, the order alternating;
the figure is the median of the per-image differences, for the detector and the captioner.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import torch

from hitlgrasp.data.records import SceneRecords
from hitlgrasp.models import threaded_roi_align
from hitlgrasp.models.captioner.inference import Explainer
from hitlgrasp.paths import DEFAULT_CAPTIONER_WEIGHTS


def timed_explanation(explainer: Explainer, image, speedups: bool) -> tuple[float, float, str]:
    """(detector seconds, captioner seconds, the sentence) with the speed-ups on or off."""
    explainer.captioner.use_half_weights(speedups)
    threaded_roi_align.use_threads(speedups)
    start = time.perf_counter()
    regions = explainer.regions(image)
    middle = time.perf_counter()
    text = explainer.caption(regions).text
    return middle - start, time.perf_counter() - middle, text


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--split", default="test")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--limit", type=int, default=100)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    explainer = Explainer.load(DEFAULT_CAPTIONER_WEIGHTS)
    records = SceneRecords(args.data, args.split)
    images = [records[i].load_image() for i in range(min(args.limit, len(records)))]
    timed_explanation(explainer, images[0], True)  # warm up both paths
    timed_explanation(explainer, images[0], False)
    times: dict[bool, list[tuple[float, float]]] = {True: [], False: []}
    differing = 0
    for round_ in range(args.rounds):
        for i, image in enumerate(images):
            first = (i + round_) % 2 == 0
            said = {}
            for speedups in (first, not first):
                detector, captioner, said[speedups] = timed_explanation(explainer, image, speedups)
                times[speedups].append((detector, captioner))
            differing += said[True] != said[False]
    for part, column in (("detector", 0), ("captioner", 1)):
        on, off = ([t[column] for t in times[s]] for s in (True, False))
        saved = statistics.median(b - a for a, b in zip(on, off))
        print(f"{part}: median {1000 * statistics.median(on):.1f} ms with the speed-ups, "
              f"{1000 * statistics.median(off):.1f} ms without; saved per image (median of pairs) {1000 * saved:.1f}")
    print(f"{len(images)} images x {args.rounds} rounds, {args.threads} threads; sentences that differ: {differing}")


if __name__ == "__main__":
    main()
