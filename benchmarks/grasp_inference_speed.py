"""Median per-image inference time of the grasp detector (batch 1) over a split.

    .venv/bin/python benchmarks/grasp_inference_speed.py --data data/sim [--mode oracle] [--threads 2]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import torch

from hitlgrasp.data.grasp_dataset import GraspDataset
from hitlgrasp.evaluation.grasp_eval import make_query
from hitlgrasp.paths import DEFAULT_GRASP_WEIGHTS
from hitlgrasp.registry import load

from cpu_steal import StealMeter


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--split", default="test")
    parser.add_argument("--mode", default="oracle", choices=["oracle", "end2end"])
    parser.add_argument("--checkpoint", type=Path)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--limit", type=int)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    loaded = load(args.checkpoint or DEFAULT_GRASP_WEIGHTS[args.mode])
    model, flip_test = loaded.model, loaded.config.eval.flip_test
    data = GraspDataset(args.data, args.split, loaded.config.model.width, loaded.config.model.height)
    count = min(args.limit or len(data), len(data))
    times = []
    with StealMeter() as steal:
        for i in range(count):
            sample = data[i]
            query = make_query(sample, args.mode)
            if query is None:
                continue
            ks = [query.k] if args.mode == "oracle" else None
            start = time.perf_counter()
            model.predict(sample.image[None], ks, top=10, flip_test=flip_test, k_classes=[query.k_class])
            times.append(time.perf_counter() - start)
    times = times[1:] or times  # the first call warms up
    print(f"{args.mode}: median {1000 * statistics.median(times):.1f} ms per image, "
          f"p90 {1000 * sorted(times)[int(0.9 * (len(times) - 1))]:.1f} ms over {len(times)} images "
          f"({args.threads} threads, {model.config.width}x{model.config.height}, {steal.describe()})")


if __name__ == "__main__":
    main()
