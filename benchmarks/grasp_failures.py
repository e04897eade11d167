"""Why K-GPN's top-1 grasp misses, in oracle mode: which kind of miss, where the first hit ranks,
and which target classes miss most.

    .venv/bin/python benchmarks/grasp_failures.py --data data/sim [--split test] [--checkpoint CKPT]

A miss is put in the first kind that fits: a grasp of another object; centre outside k's box;
centre more than FAR_PX from every label of the target ("wrong part": usually a part that the
catalogue marks as not graspable, or one hidden under another object); the nearest label's angle
30 degrees or more away; else the rectangle's size or shape.
"""

from __future__ import annotations

import argparse
import math
from collections import Counter
from pathlib import Path

import torch

from hitlgrasp.data.grasp_dataset import GraspDataset
from hitlgrasp.evaluation.grasp_eval import centre_in_box, make_query, oracle_target
from hitlgrasp.paths import DEFAULT_GRASP_WEIGHTS
from hitlgrasp.registry import load
from hitlgrasp.structures.grasp import ANGLE_THRESHOLD_DEG, Grasp, angle_difference, matches_any

FAR_PX = 8.0
MANY_LABELS = 24  # the generator once kept at most this many labels per object, drawn at random


def miss_kind(pred: Grasp, truths: list[Grasp], all_grasps: list[Grasp], k: list[float]) -> str:
    if matches_any(pred, all_grasps):
        return "another object's grasp"
    if not centre_in_box(pred, k, margin=0.0):
        return "centre outside k"
    nearest = min(truths, key=lambda t: math.hypot(t.x - pred.x, t.y - pred.y))
    if math.hypot(nearest.x - pred.x, nearest.y - pred.y) > FAR_PX:
        return f"wrong part (no label within {FAR_PX:g} px)"
    if angle_difference(pred.theta, nearest.theta) >= ANGLE_THRESHOLD_DEG:
        return "angle off"
    return "size or shape off"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--split", default="test")
    parser.add_argument("--checkpoint", type=Path, default=DEFAULT_GRASP_WEIGHTS["oracle"])
    args = parser.parse_args()
    torch.set_num_threads(2)
    loaded = load(args.checkpoint)
    model, flip_test = loaded.model, loaded.config.eval.flip_test
    data = GraspDataset(args.data, args.split, loaded.config.model.width, loaded.config.model.height)
    kinds: Counter[str] = Counter()
    first_hit: Counter[int] = Counter()  # 0: no correct grasp in the top 10
    targets: Counter[str] = Counter()
    class_misses: Counter[str] = Counter()
    many, many_misses = 0, 0  # targets with MANY_LABELS or more labels, and misses there
    for i in range(len(data)):
        sample = data[i]
        query = make_query(sample, "oracle")
        if query is None:
            continue
        ranked = [p.grasp for p in model.predict(sample.image[None], [query.k], top=10, flip_test=flip_test,
                                                 k_classes=[query.k_class])[0]]
        hits = [matches_any(g, query.truths) for g in ranked]
        name = sample.class_name(oracle_target(sample))
        many_labelled = len(query.truths) >= MANY_LABELS
        many += many_labelled
        targets[name] += 1
        class_misses[name] += not (hits and hits[0])
        first_hit[hits.index(True) + 1 if any(hits) else 0] += 1
        if not ranked:
            kinds["no grasp predicted"] += 1
        elif hits[0]:
            kinds["top-1 correct"] += 1
        else:
            kinds[miss_kind(ranked[0], query.truths, sample.grasps, query.k.tolist())] += 1
            many_misses += many_labelled
    total = sum(kinds.values())
    print(f"{total} images; top-1: " + ", ".join(f"{k} {v}" for k, v in kinds.most_common()))
    ranks = [f"{rank}: {first_hit[rank]}" for rank in sorted(first_hit) if rank > 0]
    print("rank of the first correct grasp: " + ", ".join(ranks + [f"none in top 10: {first_hit[0]}"]))
    worst = [f"{name} {class_misses[name]}/{targets[name]}" for name, _ in class_misses.most_common(8)]
    print("top-1 misses by target class (most first): " + ", ".join(worst))
    misses = total - kinds["top-1 correct"]
    print(f"targets with {MANY_LABELS} or more labels: {many} of {total}, top-1 missed on {many_misses} "
          f"(of {misses} misses)")


if __name__ == "__main__":
    main()
