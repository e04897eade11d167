"""Time to ground one sentence on one image, image and text encoders included (no cached sentence vectors).

    .venv/bin/python benchmarks/grounding_speed.py --data data/sim [--encoder bert|transformer] [--checkpoint CKPT]
        [--no-regions] [--every-thread]

Also times a correction on an image already seen (the text encoder and fusion only), as the
interactive loop re-plans after a person's sentence. A model with a region choice runs the region
detector on each image too (the pipelines have its regions already), unless ``--no-regions``. The sentence is
grounded on one thread, as ``hitlgrasp ground`` and the pipelines do (models/few_threads.py), unless
``--every-thread``.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import torch

from hitlgrasp.data.grounding_dataset import GroundingDataset
from hitlgrasp.models.few_threads import use_few_threads
from hitlgrasp.models.grounding.inference import grounding_threshold, region_reader
from hitlgrasp.paths import DEFAULT_GROUNDING_WEIGHTS
from hitlgrasp.registry import load


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--split", default="test")
    parser.add_argument("--encoder", default="bert", choices=["bert", "transformer"])
    parser.add_argument("--checkpoint", type=Path)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--limit", type=int, default=200)
    parser.add_argument("--no-regions", action="store_true", help="the one-stage model's own box")
    parser.add_argument("--every-thread", action="store_true", help="the sentence on every thread, not on one")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    use_few_threads(not args.every_thread)
    loaded = load(args.checkpoint or DEFAULT_GROUNDING_WEIGHTS[args.encoder])
    model, config = loaded.model, loaded.config
    reader = region_reader(config, not args.no_regions)
    threshold = grounding_threshold(config, reader is not None)
    data = GroundingDataset(args.data, args.split, config.model.width, config.model.height, styles=("human",))
    whole, correction = [], []
    for i in range(min(args.limit, len(data))):
        sample = data[i]
        if not sample.queries:
            continue
        text = sample.queries[0].text
        model.clear_text_cache()
        start = time.perf_counter()
        features = model.image_features(sample.image[None])
        table = None if reader is None else reader.table(sample.image)
        model.ground_sentence(features, text, threshold, table)
        whole.append(time.perf_counter() - start)
        model.clear_text_cache()
        start = time.perf_counter()
        model.ground_sentence(features, text + " please", threshold, table)
        correction.append(time.perf_counter() - start)
    whole, correction = whole[1:], correction[1:]  # the first call warms up
    print(f"{args.encoder}: median {1000 * statistics.median(whole):.1f} ms per sentence and image "
          f"(p90 {1000 * sorted(whole)[int(0.9 * (len(whole) - 1))]:.1f}); a correction on a seen image "
          f"{1000 * statistics.median(correction):.1f} ms; {len(whole)} images, {args.threads} threads, "
          f"{config.model.width}x{config.model.height}, {'with' if reader else 'without'} the region detector")


if __name__ == "__main__":
    with torch.no_grad():
        main()
