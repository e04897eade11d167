"""Where the region detector's time goes on one image, stage by stage, at each number of RPN proposals kept
(``model.rpn_post_nms_test``, an inference setting), and with ``--map`` the val mAP@0.5 each gives.

    .venv/bin/python benchmarks/detector_speed.py --data data/sim [--proposals 300,100] [--map] [--threads 2]

Stages: the backbone with its pyramid, the RPN, the box head on the proposals, the region vectors of the
detections, and the crop classifier's renaming. Choose a setting on val; test only reports.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import torch

from hitlgrasp.data.detection_dataset import DetectionDataset
from hitlgrasp.evaluation.detection_eval import mean_average_precision
from hitlgrasp.models.region_detector.training import detections
from hitlgrasp.paths import DEFAULT_DETECTOR_WEIGHTS
from hitlgrasp.registry import load

STAGES = ("backbone", "rpn", "box head", "region vectors", "crop classifier")


def stage_times(model, image: torch.Tensor) -> list[float]:
    d = model.detector
    marks = [time.perf_counter()]
    batch, _ = d.transform([image])
    features = d.backbone(batch.tensors)
    marks.append(time.perf_counter())
    proposals, _ = d.rpn(batch, features)
    marks.append(time.perf_counter())
    found, _ = d.roi_heads(features, proposals, batch.image_sizes)
    marks.append(time.perf_counter())
    vectors = d.roi_heads.box_head(d.roi_heads.box_roi_pool(features, [f["boxes"] for f in found], batch.image_sizes))
    marks.append(time.perf_counter())
    if model.crop_classifier is not None:
        model._renamed(batch.tensors, found, vectors)
    marks.append(time.perf_counter())
    return [b - a for a, b in zip(marks, marks[1:])]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--split", default="val")
    parser.add_argument("--checkpoint", type=Path, default=DEFAULT_DETECTOR_WEIGHTS)
    parser.add_argument("--proposals", default="300,100")
    parser.add_argument("--images", type=int, default=40, help="images timed")
    parser.add_argument("--map", action="store_true", help="also score mAP@0.5 on the whole split")
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    loaded = load(args.checkpoint)
    model, size = loaded.model.eval(), loaded.config.model
    data = DetectionDataset(args.data, args.split, size.width, size.height)
    rpn = model.detector.rpn
    for count in (int(n) for n in args.proposals.split(",")):
        rpn._pre_nms_top_n["testing"], rpn._post_nms_top_n["testing"] = 2 * count, count
        with torch.inference_mode():
            times = [stage_times(model, data[i].image) for i in range(min(args.images, len(data)))][1:]
        medians = [1000 * statistics.median(t[k] for t in times) for k in range(len(STAGES))]
        whole = 1000 * statistics.median(sum(t) for t in times)
        line = f"{count} proposals: {whole:.1f} ms (" + ", ".join(
            f"{name} {ms:.1f}" for name, ms in zip(STAGES, medians)) + ")"
        if args.map:
            line += f"; mAP@0.5 {mean_average_precision(detections(model, data, len(data)), 0.5)['mAP']:.2f}"
        print(line, flush=True)


if __name__ == "__main__":
    main()
