"""Fit the captioner's beam ranker (models/captioner/beam_ranker.py) and choose its regularisation on val.

It decodes the final beams of the first ``--train-images`` training images and of the val images with the
committed (or ``--checkpoint``) captioner, judges every beam with the sentence checker, fits a logistic
regression on the training beams at three regularisation strengths, and prints the share of val images
whose chosen beam is right, for the committed rule and for each fit (the fitted images' share beside
it). With ``--write FILE`` it writes the best fit on val as JSON, for
``hitlgrasp export weights/captioner --out weights/captioner --set model.beam_ranker="$(cat FILE)" --force``.

``--fit-data DIR`` fits on the images of another generated root instead (all of its splits, in order, up to
``--train-images``): one that no model was trained on, so that its beams are as right and as wrong as the
beams of a new scene are, which the training images' beams are not (the captioner and the detector learnt
those images).

``--label graspable`` fits and chooses on a stricter notion of right: the sentence is true, and one of the
subjects it holds for is collision-free *and* has labelled grasps (an object partly out of view may have
none). ``--label grasped`` asks more, what a robot that goes on to grasp needs: the sentence is true, and
K-GPN's top grasp on the true box of one of its subjects is right (as Table 1 scores it: any collision-free
object's grasp), so that the ranker also learns which objects the robot's own grasps fail on. Every share is
printed for every choice.

    .venv/bin/python benchmarks/beam_ranker.py --data data/sim [--train-images 900]
        [--label right|graspable|grasped] [--fit-data DIR] [--beams FILE.pt] [--write FILE]
"""

from __future__ import annotations

import argparse
import itertools
import math
from pathlib import Path

import torch

from hitlgrasp.data.grasp_dataset import GraspDataset, GraspSample
from hitlgrasp.data.records import SceneRecord
from hitlgrasp.evaluation.caption_eval import graspable_right, judge
from hitlgrasp.evaluation.grasp_eval import make_query
from hitlgrasp.evaluation.metrics import correctness
from hitlgrasp.language.checker import DescriptionError, check_description
from hitlgrasp.models.captioner.beam_ranker import all_features, best_index, fit
from hitlgrasp.models.captioner.config import RANKER_SIZES, BeamRanker
from hitlgrasp.models.captioner.region_check import choose, final_beams
from hitlgrasp.models.region_detector.inputs import region_inputs
from hitlgrasp.pipelines.features import SceneFeatures
from hitlgrasp.pipelines.parts import Parts
from hitlgrasp.pipelines.planner import Planner

DECAYS = (1e-4, 1e-3, 1e-2)
# each beam's features, the committed rule's pick, and whether each beam is right, right with a graspable
# subject, right with a subject that K-GPN grasps right
Image = tuple[list[list[float]], int, list[bool], list[bool], list[bool]]
RIGHT, GRASPABLE, GRASPED = 2, 3, 4  # where an Image holds its beams' verdicts
LABELS = {"right": RIGHT, "graspable": GRASPABLE, "grasped": GRASPED}


def grasped_objects(planner: Planner, scene: SceneFeatures, record: SceneRecord, sample: GraspSample) -> set[int]:
    """The collision-free objects with labelled grasps on whose true box K-GPN's top grasp is right, scored
    as Table 1 scores it (a grasp of any collision-free object)."""
    query = make_query(sample, "end2end", any_free=True)
    if query is None:
        return set()
    boxes = {o.index: list(o.box) for o in record.scene.objects}
    hits = set()
    for index in record.free_objects_with_grasps():
        grasps = planner.grasps(scene, boxes[index])
        if grasps and correctness([grasps[0].grasp], query.truths, 1)[0]:
            hits.add(index)
    return hits


def grasped_right(text: str, record: SceneRecord, grasped: set[int]) -> bool:
    """Right, and about a subject (one it holds for) in ``grasped``."""
    if not judge(text, record)[0]:
        return False
    try:
        subjects = check_description(text, record.scene, record.lvmrd.graph).subject_indices
    except DescriptionError:
        return False
    return any(s in grasped for s in subjects)


def split_beams(parts: Parts, data: Path, split: str, limit: int | None) -> list[Image]:
    planner, explainer = Planner(parts), parts.explainer()
    captioner, c, d = explainer.captioner, explainer.captioner.config, explainer.detector.config
    k = parts.grasp_detector(True).config
    dataset = GraspDataset(data, split, k.width, k.height)
    images = []
    with torch.inference_mode():
        for i in range(min(limit or len(dataset), len(dataset))):
            record = dataset.records[i]
            scene = planner.features(record.load_image())
            regions = scene.regions()
            beams, read = (x[0] for x in final_beams(captioner, [region_inputs(regions, d.width, d.height,
                                                                               c.class_features)], [regions]))
            rule = choose(beams, read, c.region_min_score, c.support_weight)
            picked = next(k for k, b in enumerate(beams) if b is rule)
            grasped = grasped_objects(planner, scene, record, dataset[i])
            images.append((all_features(beams, read, c.region_min_score, d.width, d.height), picked,
                           [judge(b.text, record)[0] for b in beams], [graspable_right(b.text, record) for b in beams],
                           [grasped_right(b.text, record, grasped) for b in beams]))
    return images


def fit_beams(parts: Parts, data: Path, fit_data: Path | None, limit: int) -> list[Image]:
    """The beams to fit on: the first ``limit`` training images of ``data``, or the first ``limit`` images
    of every split of ``fit_data``."""
    if fit_data is None:
        return split_beams(parts, data, "train", limit)
    images: list[Image] = []
    for split in ("train", "val", "test"):
        if len(images) < limit:
            images += split_beams(parts, fit_data, split, limit - len(images))
    return images


def right_share(images: list[Image], ranker: BeamRanker | None, label: int = RIGHT) -> float:
    """Percent of images whose chosen beam is right by ``label`` (RIGHT, GRASPABLE or GRASPED)."""
    def pick(features: list[list[float]], rule: int) -> int:
        return rule if ranker is None else best_index(ranker, features)

    return 100.0 * sum(image[label][pick(image[0], image[1])] for image in images) / len(images)


def shares(images: list[Image], ranker: BeamRanker | None) -> str:
    return ", ".join(f"{right_share(images, ranker, column):.1f}% {name}" for name, column in LABELS.items())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--train-images", type=int, default=900)
    parser.add_argument("--fit-data", type=Path, default=None,
                        help="fit on this root's images (every split) instead of --data's training images")
    parser.add_argument("--val-images", type=int, default=None)
    parser.add_argument("--write", type=Path, default=None, help="write the best fit on val here (JSON)")
    parser.add_argument("--beams", type=Path, default=None,
                        help="keep the decoded beams' features here (torch.save) and read them back on the next "
                             "run, which must use the same captioner and options")
    parser.add_argument("--label", choices=tuple(LABELS), default="right",
                        help="what the ranker learns to predict and is chosen by on val")
    args = parser.parse_args()
    label = LABELS[args.label]
    parts = Parts()
    d = parts.explainer().detector.config
    if args.beams is not None and args.beams.exists():
        train, val = torch.load(args.beams)
    else:
        train = fit_beams(parts, args.data, args.fit_data, args.train_images)
        val = split_beams(parts, args.data, "val", args.val_images)
        if args.beams is not None:
            torch.save((train, val), args.beams)
    x = torch.tensor([f for image in train for f in image[0]])
    some = ", ".join(f"{100.0 * sum(any(image[column]) for image in val) / len(val):.1f}% {name}"
                     for name, column in LABELS.items())
    print(f"{len(train)} images to fit on, {len(val)} val images; some beam right on val: {some}")
    print(f"committed rule: val {shares(val, None)} (fitted images {shares(train, None)})")
    committed = parts.explainer().captioner.config.beam_ranker
    if committed is not None:
        print(f"committed ranker: val {shares(val, committed)} (fitted images {shares(train, committed)})")
    best, best_share = None, -math.inf
    for (fitted_on, column), size, decay in itertools.product(LABELS.items(), RANKER_SIZES[1:], DECAYS):
        y = torch.tensor([float(ok) for image in train for ok in image[column]])
        ranker = fit(x[:, :size], y, decay, d.width, d.height)
        print(f"logistic fitted on {fitted_on}, {size} features, decay {decay:g}: val {shares(val, ranker)} "
              f"(fitted images {shares(train, ranker)})")
        share = right_share(val, ranker, label)
        if column == label and share > best_share:
            best, best_share = ranker, share
    if args.write and best is not None:
        args.write.write_text(best.model_dump_json())
        print(f"wrote the fit with val {best_share:.1f}% to {args.write}")


if __name__ == "__main__":
    main()
