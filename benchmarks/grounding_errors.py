"""Where a grounding model's box goes when it is wrong, over the root's own sentences (robot and human).

    .venv/bin/python benchmarks/grounding_errors.py --data data/sim [--split val] [--encoder bert|transformer]
        [--checkpoint CKPT] [--limit 60] [--no-regions]

Each sentence about an object of the scene falls in the first kind that fits its best box (the
"not found" decision is left out: only where the box went): IoU >= 0.5 with the subject ("right"),
with another object of the subject's class, with the sentence's other named object, with a third
object; else a near miss (IoU >= 0.25) of the subject or of another object; else no object. Also
the right share where the subject's class is alone in the scene and where it is not. A model with a
region choice chooses among the region detector's regions, unless ``--no-regions``.
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

import torch

from hitlgrasp.data.grounding_dataset import GroundingDataset
from hitlgrasp.evaluation.metrics import box_iou
from hitlgrasp.models.grounding.inference import region_reader
from hitlgrasp.paths import DEFAULT_GROUNDING_WEIGHTS
from hitlgrasp.registry import load

NEAR_MISS = 0.25


def error_kind(iou: dict[int, float], subject: int, names: dict[int, str], text: str, threshold: float) -> str:
    best = max(iou, key=iou.get)
    if iou[best] >= threshold:
        if best == subject:
            return "right"
        if names[best] == names[subject]:
            return "another object of the subject's class"
        return "the sentence's other named object" if names[best] in text else "a third object"
    if iou[best] >= NEAR_MISS:
        return "near miss of the subject" if best == subject else "near miss of another object"
    return "no object"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--split", default="val")
    parser.add_argument("--encoder", default="bert", choices=["bert", "transformer"])
    parser.add_argument("--checkpoint", type=Path)
    parser.add_argument("--limit", type=int, default=60, help="the first N images of the split")
    parser.add_argument("--no-regions", action="store_true", help="the one-stage model's own box")
    args = parser.parse_args()
    loaded = load(args.checkpoint or DEFAULT_GROUNDING_WEIGHTS[args.encoder])
    model, config = loaded.model.eval(), loaded.config
    reader = region_reader(config, not args.no_regions)
    data = GroundingDataset(args.data, args.split, config.model.width, config.model.height)
    kinds: Counter[str] = Counter()
    by_uniqueness: Counter[tuple[bool, bool]] = Counter()
    for i in range(min(args.limit, len(data))):
        sample = data[i]
        if not sample.queries:
            continue
        features = model.image_features(sample.image[None])
        index = torch.zeros(len(sample.queries), dtype=torch.long)
        tables = None if reader is None else [reader.table(sample.image)]
        results = model.ground_features(features, index, [q.text for q in sample.queries], regions=tables)
        counts = Counter(sample.names.values())
        for query, result in zip(sample.queries, results):
            iou = {k: box_iou(result.box, box.tolist()) for k, box in sample.boxes.items()}
            kind = error_kind(iou, query.subject, sample.names, query.text, config.eval.iou)
            kinds[kind] += 1
            by_uniqueness[(counts[sample.names[query.subject]] == 1, kind == "right")] += 1
    total = sum(kinds.values())
    how = "the box chosen among the regions" if reader else "the model's own box"
    print(f"{total} sentences on the first {min(args.limit, len(data))} {args.split} images, {how}")
    for kind, count in kinds.most_common():
        print(f"  {kind:40s} {100 * count / total:5.1f}%")
    for alone in (True, False):
        right, wrong = by_uniqueness[(alone, True)], by_uniqueness[(alone, False)]
        label = "subject's class alone in the scene" if alone else "subject's class repeated"
        print(f"  {label:40s} {100 * right / max(1, right + wrong):5.1f}% right of {right + wrong}")


if __name__ == "__main__":
    main()
