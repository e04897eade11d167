"""Fit the captioner's beam ranker (models/captioner/beam_ranker.py) and choose its regularisation on val.

It decodes the final beams of the first ``--train-images`` training images and of the val images with the
committed (or ``--checkpoint``) captioner, judges every beam with the sentence checker, fits a logistic
regression on the training beams at three regularisation strengths, and prints the share of val images
whose chosen beam is right, for the committed rule and for each fit (the training images' share beside
it). With ``--write FILE`` it writes the best fit on val as JSON, for
``hitlgrasp export weights/captioner --out weights/captioner --set model.beam_ranker="$(cat FILE)" --force``.

    .venv/bin/python benchmarks/beam_ranker.py --data data/sim [--train-images 900] [--write FILE]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import torch

from hitlgrasp.data.records import SceneRecords
from hitlgrasp.evaluation.caption_eval import judge
from hitlgrasp.models.captioner.beam_ranker import all_features, best_index, fit
from hitlgrasp.models.captioner.config import BeamRanker
from hitlgrasp.models.captioner.region_check import choose, final_beams
from hitlgrasp.models.region_detector.inputs import region_inputs
from hitlgrasp.pipelines.parts import Parts

DECAYS = (1e-4, 1e-3, 1e-2)
Image = tuple[list[list[float]], int, list[bool]]  # each beam's features, the committed rule's pick, each beam right


def split_beams(parts: Parts, data: Path, split: str, limit: int | None) -> list[Image]:
    explainer = parts.explainer()
    captioner, c, d = explainer.captioner, explainer.captioner.config, explainer.detector.config
    records = SceneRecords(data, split)
    images = []
    with torch.inference_mode():
        for i in range(min(limit or len(records), len(records))):
            record = records[i]
            regions = explainer.regions(record.load_image())
            beams, read = (x[0] for x in final_beams(captioner, [region_inputs(regions, d.width, d.height,
                                                                               c.class_features)], [regions]))
            rule = choose(beams, read, c.region_min_score, c.support_weight)
            picked = next(k for k, b in enumerate(beams) if b is rule)
            images.append((all_features(beams, read, c.region_min_score, d.width, d.height), picked,
                           [judge(b.text, record)[0] for b in beams]))
    return images


def right_share(images: list[Image], ranker: BeamRanker | None) -> float:
    def pick(features: list[list[float]], rule: int) -> int:
        return rule if ranker is None else best_index(ranker, features)

    return 100.0 * sum(right[pick(features, rule)] for features, rule, right in images) / len(images)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--train-images", type=int, default=900)
    parser.add_argument("--val-images", type=int, default=None)
    parser.add_argument("--write", type=Path, default=None, help="write the best fit on val here (JSON)")
    args = parser.parse_args()
    parts = Parts()
    d = parts.explainer().detector.config
    train = split_beams(parts, args.data, "train", args.train_images)
    val = split_beams(parts, args.data, "val", args.val_images)
    x = torch.tensor([f for features, _, _ in train for f in features])
    y = torch.tensor([float(ok) for _, _, right in train for ok in right])
    print(f"{len(train)} training images, {len(val)} val images; some beam right on val: "
          f"{100.0 * sum(any(right) for _, _, right in val) / len(val):.1f}%")
    print(f"committed rule: val {right_share(val, None):.1f}% right (training images {right_share(train, None):.1f}%)")
    best, best_share = None, -math.inf
    for decay in DECAYS:
        ranker = fit(x, y, decay, d.width, d.height)
        share = right_share(val, ranker)
        print(f"logistic, decay {decay:g}: val {share:.1f}% right (training images {right_share(train, ranker):.1f}%)")
        if share > best_share:
            best, best_share = ranker, share
    if args.write and best is not None:
        args.write.write_text(best.model_dump_json())
        print(f"wrote the fit with val {best_share:.1f}% to {args.write}")


if __name__ == "__main__":
    main()
