"""K-GPN given the target's labelled box as k, and given the region detector's box of it: how much the
pipelines lose because the k they hand over is a detected box, not a labelled one.

    .venv/bin/python benchmarks/k_from_regions.py --data data/sim [--split val] [--checkpoint CKPT]
        [--detector DIR [DIR ...]]

Each scene's target is the oracle's (``make_query``); scenes where a detector's regions hold none that
overlaps it by IoU 0.5 are left out of every figure, so that all score the same scenes. With several
detectors (the same weights exported with other inference settings, for example), each detector's boxes
are scored, with their mean IoU with the labelled box. R@1 is scored on the target's
grasps, with the checkpoint's eval settings (test-time flip for the committed K-GPN). Run it on val to
choose a K-GPN; test only reports.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch
from torchvision.ops import box_iou

from hitlgrasp.data.grasp_dataset import GraspDataset
from hitlgrasp.evaluation.grasp_eval import make_query
from hitlgrasp.models.grasp_detector.training import detected_box, split_region_boxes
from hitlgrasp.paths import DEFAULT_GRASP_WEIGHTS
from hitlgrasp.registry import load
from hitlgrasp.structures.grasp import matches_any


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--split", default="val")
    parser.add_argument("--checkpoint", type=Path, default=DEFAULT_GRASP_WEIGHTS["oracle"])
    parser.add_argument("--detector", nargs="+", default=["weights/region_detector"])
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    if len(set(args.detector)) < len(args.detector):
        parser.error("--detector names a detector twice")
    torch.set_num_threads(args.threads)
    loaded = load(args.checkpoint)
    model, config = loaded.model.eval(), loaded.config
    m = config.model
    regions = [split_region_boxes(args.data, args.split, path, m.width, m.height) for path in args.detector]
    data = GraspDataset(args.data, args.split, m.width, m.height)
    names = ["labelled", *args.detector]
    hits, overlap = dict.fromkeys(names, 0), dict.fromkeys(args.detector, 0.0)
    scored = missed = 0
    for i in range(len(data)):
        sample = data[i]
        query = make_query(sample, "oracle")
        if query is None:
            continue
        boxes = [detected_box(found.get(sample.image_id), query.k) for found in regions]
        if any(box is None for box in boxes):
            missed += 1
            continue
        scored += 1
        for name, k in zip(names, [query.k, *boxes]):
            top = model.predict(sample.image[None], [k], top=1, flip_test=config.eval.flip_test)[0]
            hits[name] += bool(top) and matches_any(top[0].grasp, query.truths)
            if name in overlap:
                overlap[name] += box_iou(k[None].float(), query.k[None].float()).item()
    print(f"{args.checkpoint} on {args.data} {args.split}: {scored} scenes ({missed} whose target some "
          f"detector's regions miss by IoU 0.5 left out); R@1 with the labelled box "
          f"{100.0 * hits['labelled'] / scored:.1f}")
    for name in args.detector:
        print(f"  with {name}'s box: R@1 {100.0 * hits[name] / scored:.1f}, mean IoU with the labelled box "
              f"{overlap[name] / scored:.3f}")



if __name__ == "__main__":
    main()
