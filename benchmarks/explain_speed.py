"""Time to explain one image: the region detector and the captioner's beam search (issue target: 60 ms).

    .venv/bin/python benchmarks/explain_speed.py --data data/sim [--checkpoint CKPT] [--threads 2]
        [--set beam_size=5 ...] [--full-precision] [--one-thread-roi-align] [--every-thread]

``--set KEY=VALUE`` (a JSON value) changes one of the captioner's inference settings for the run, to time
a setting before it is written into the weights' config; ``--full-precision``: beam search multiplies by the
decoder's own single-precision matrices, not half-precision copies (half_decoding.py);
``--one-thread-roi-align``: RoIAlign pools its boxes in torchvision's one call (models/threaded_roi_align.py);
``--every-thread``: beam search runs on every thread, not on one (models/few_threads.py).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import torch

from hitlgrasp.data.records import SceneRecords
from hitlgrasp.models import threaded_roi_align
from hitlgrasp.models.captioner.inference import Explainer
from hitlgrasp.models.few_threads import use_few_threads
from hitlgrasp.paths import DEFAULT_CAPTIONER_WEIGHTS


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--split", default="test")
    parser.add_argument("--checkpoint", type=Path, default=DEFAULT_CAPTIONER_WEIGHTS)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--limit", type=int, default=100)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--full-precision", action="store_true", help="beam search without half-precision weights")
    parser.add_argument("--one-thread-roi-align", action="store_true", help="RoIAlign in one call")
    parser.add_argument("--every-thread", action="store_true", help="beam search on every thread, not on one")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    explainer = Explainer.load(args.checkpoint)
    if args.full_precision:
        explainer.captioner.use_half_weights(False)
    threaded_roi_align.use_threads(not args.one_thread_roi_align)
    use_few_threads(not args.every_thread)
    changes = {key: json.loads(value) for key, value in (item.split("=", 1) for item in args.set)}
    config = explainer.captioner.config
    explainer.captioner.config = config.model_validate({**config.model_dump(), **changes})
    records = SceneRecords(args.data, args.split)
    whole, detect = [], []
    for i in range(min(args.limit, len(records))):
        image = records[i].load_image()
        start = time.perf_counter()
        regions = explainer.regions(image)
        middle = time.perf_counter()
        explainer.caption(regions)
        end = time.perf_counter()
        whole.append(end - start)
        detect.append(middle - start)
    whole, detect = whole[1:], detect[1:]  # the first call warms up
    print(f"explain: median {1000 * statistics.median(whole):.1f} ms per image (p90 "
          f"{1000 * sorted(whole)[int(0.9 * (len(whole) - 1))]:.1f}), of which the detector "
          f"{1000 * statistics.median(detect):.1f} ms; {len(whole)} images, {args.threads} threads")


if __name__ == "__main__":
    main()
