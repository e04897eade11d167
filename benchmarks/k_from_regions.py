"""K-GPN given the target's labelled box as k, and given the region detector's box of it: how much the
pipelines lose because the k they hand over is a detected box, not a labelled one.

    .venv/bin/python benchmarks/k_from_regions.py --data data/sim [--split val] [--checkpoint CKPT]

Each scene's target is the oracle's (``make_query``); scenes where no detected region overlaps it by IoU
0.5 are left out of both figures, so that both score the same scenes. R@1 is scored on the target's
grasps, with the checkpoint's eval settings (test-time flip for the committed K-GPN). Run it on val to
choose a K-GPN; test only reports.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch

from hitlgrasp.data.grasp_dataset import GraspDataset
from hitlgrasp.evaluation.grasp_eval import make_query
from hitlgrasp.models.grasp_detector.training import detected_box
from hitlgrasp.models.region_detector.cache import load_detector, split_regions
from hitlgrasp.paths import DEFAULT_GRASP_WEIGHTS
from hitlgrasp.registry import load
from hitlgrasp.structures.grasp import matches_any


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--split", default="val")
    parser.add_argument("--checkpoint", type=Path, default=DEFAULT_GRASP_WEIGHTS["oracle"])
    parser.add_argument("--detector", default="weights/region_detector")
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    loaded = load(args.checkpoint)
    model, config = loaded.model.eval(), loaded.config
    m = config.model
    detector, sha = load_detector(args.detector)
    c = detector.config
    scale = torch.tensor([m.width / c.width, m.height / c.height] * 2)
    regions = {record.image_id: found.boxes.float() * scale
               for record, found in split_regions(args.data, args.split, detector, sha)}
    data = GraspDataset(args.data, args.split, m.width, m.height)
    hits = {"labelled": 0, "detected": 0}
    scored = missed = 0
    for i in range(len(data)):
        sample = data[i]
        query = make_query(sample, "oracle")
        if query is None:
            continue
        box = detected_box(regions.get(sample.image_id), query.k)
        if box is None:
            missed += 1
            continue
        scored += 1
        for name, k in (("labelled", query.k), ("detected", box)):
            top = model.predict(sample.image[None], [k], top=1, flip_test=config.eval.flip_test)[0]
            hits[name] += bool(top) and matches_any(top[0].grasp, query.truths)
    print(f"{args.checkpoint} on {args.data} {args.split}: {scored} scenes ({missed} whose target no region "
          f"overlaps by IoU 0.5 left out); R@1 with the labelled box {100.0 * hits['labelled'] / scored:.1f}, "
          f"with the detected box {100.0 * hits['detected'] / scored:.1f}")


if __name__ == "__main__":
    main()
