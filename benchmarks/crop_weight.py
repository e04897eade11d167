"""The region detector's mAP@0.5 on val for each weight of its crop classifier against the box head.

    .venv/bin/python benchmarks/crop_weight.py --data data/sim [--checkpoint CKPT] [--weights 0.3,0.5,0.7]
        [--labels 1] [--split val] [--limit N]

``crop_weight`` (model.crop_classifier) is an inference setting: 0 keeps the box head's scores, 1 only
the crop classifier's. It is chosen here on val, never on test, and written into the detector's config.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch

from hitlgrasp.data.detection_dataset import DetectionDataset
from hitlgrasp.evaluation.detection_eval import mean_average_precision
from hitlgrasp.models.region_detector.training import detections
from hitlgrasp.registry import load


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--checkpoint", type=Path, default=Path("weights/region_detector"))
    parser.add_argument("--weights", default="0.3,0.5,0.7")
    parser.add_argument("--labels", type=int, default=1, help="labels_per_region")
    parser.add_argument("--split", default="val")
    parser.add_argument("--limit", type=int, default=None)
    args = parser.parse_args()
    torch.set_num_threads(2)
    loaded = load(args.checkpoint)
    model, size = loaded.model, loaded.config.model
    if model.crop_classifier is None:
        raise SystemExit(f"{args.checkpoint} has no crop classifier")
    data = DetectionDataset(args.data, args.split, size.width, size.height)
    count = min(args.limit or len(data), len(data))
    for weight in (float(w) for w in args.weights.split(",")):
        classifier = model.crop_classifier
        classifier.config = classifier.config.model_copy(update={"crop_weight": weight,
                                                                 "labels_per_region": args.labels})
        result = mean_average_precision(detections(model, data, count), 0.5)
        print(f"crop_weight {weight:g}, labels_per_region {args.labels}: mAP@0.5 {result['mAP']:.2f} "
              f"({args.split}, {count} images)", flush=True)


if __name__ == "__main__":
    main()
