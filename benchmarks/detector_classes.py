"""How often the region detector names an object right, class by class, and what it takes it for.

    .venv/bin/python benchmarks/detector_classes.py --data data/sim [--split val] [--checkpoint CKPT]

For each object of the split: the detection with the best score among those with IoU >= 0.5 with
it, and whether its class is the object's ("-miss-": no detection overlaps it that much). Regions come
from the shared region cache ($HITLGRASP_CACHE).
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

import torch
from torchvision.ops import box_iou

from hitlgrasp.models.region_detector.cache import load_detector, split_regions
from hitlgrasp.structures.scene import CLASSES

MISS = "-miss-"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--split", default="val")
    parser.add_argument("--checkpoint", default="weights/region_detector")
    args = parser.parse_args()
    detector, sha = load_detector(args.checkpoint)
    confused: Counter[tuple[str, str]] = Counter()
    total: Counter[str] = Counter()
    right: Counter[str] = Counter()
    for record, regions in split_regions(args.data, args.split, detector, sha):
        for obj in record.scene.objects:
            total[obj.name] += 1
            overlap = (box_iou(torch.tensor([obj.box], dtype=torch.float), regions.boxes)[0] >= 0.5
                       if len(regions.boxes) else torch.zeros(0, dtype=torch.bool))
            if not overlap.any():
                confused[(obj.name, MISS)] += 1
                continue
            named = CLASSES[int(regions.labels[int(torch.where(overlap, regions.scores, -1.0).argmax())])]
            if named == obj.name:
                right[obj.name] += 1
            else:
                confused[(obj.name, named)] += 1
    print(f"named right: {100 * sum(right.values()) / max(1, sum(total.values())):.1f}% of {sum(total.values())} "
          f"objects ({args.split})")
    for name in sorted(total, key=lambda c: right[c] / total[c]):
        taken_for = [f"{other} {count}" for (truth, other), count in confused.most_common() if truth == name][:3]
        print(f"  {name:18s} {100 * right[name] / total[name]:5.1f}% of {total[name]:3d}; taken for: "
              f"{', '.join(taken_for)}")


if __name__ == "__main__":
    main()
