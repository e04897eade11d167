"""Where SceneText-BERT loses: for each scene, what the robot said, where its sentence was grounded and
whether K-GPN's top grasp there is right.

    .venv/bin/python benchmarks/scene_text_failures.py --data data/sim [--split val] [--limit N] [--captioner CKPT]

Buckets (protocol any-free), each split by whether the top grasp is right: the grounded box on a
collision-free object with labelled grasps (by how well it fits it), on a collision-free object without
any (no grasp on it can count), on an object that is not free (the explanation's subject not free, or
free but the box on another object), on no object, or the sentence not found. Val by default: a
breakdown to choose the next change on.
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

import torch
from torchvision.ops import box_iou

from hitlgrasp.data.grasp_dataset import GraspDataset
from hitlgrasp.data.records import SceneRecord
from hitlgrasp.evaluation.grasp_eval import make_query
from hitlgrasp.language.checker import DescriptionError, check_description
from hitlgrasp.paths import DEFAULT_CAPTIONER_WEIGHTS
from hitlgrasp.pipelines.parts import Parts
from hitlgrasp.pipelines.planner import Planner
from hitlgrasp.structures.grasp import Grasp, matches_any


def bucket(planner: Planner, record: SceneRecord, truths: list[Grasp]) -> str:
    scene = planner.features(record.load_image())
    plan = planner.scene_text(scene, "bert")
    hit = bool(plan.grasps) and matches_any(plan.grasps[0].grasp, truths)
    grasp = f"grasp {'right' if hit else 'wrong'}"
    if plan.box is None:
        return f"not found, {grasp}"
    objects = record.scene.objects
    overlap = box_iou(torch.tensor([plan.box]), torch.tensor([list(o.box) for o in objects]))[0]
    best = int(overlap.argmax())
    if float(overlap[best]) < 0.5:
        return f"box on no object, {grasp}"
    free = set(record.lvmrd.collision_free)
    if objects[best].index in free:
        if objects[best].index not in record.free_objects_with_grasps():
            return f"free object without labelled grasps, {grasp}"
        iou = "IoU >= 0.8" if float(overlap[best]) >= 0.8 else "IoU 0.5-0.8"
        return f"free object ({iou}), {grasp}"
    try:
        result = check_description(plan.explanation or "", record.scene, record.lvmrd.graph)
        said_free = result.subject_collision_free
        on_subject = objects[best].index in result.subject_indices or objects[best].name == result.parsed.subject
    except DescriptionError:
        said_free, on_subject = False, False
    if said_free:
        return f"object not free, the sentence's subject free (grounding), {grasp}"
    return (f"object not free, the sentence's subject not free, {grasp}" if on_subject
            else f"object not free, neither the subject nor free, {grasp}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--split", default="val")
    parser.add_argument("--limit", type=int)
    parser.add_argument("--captioner", type=Path, default=DEFAULT_CAPTIONER_WEIGHTS, help="captioner checkpoint")
    args = parser.parse_args()
    torch.set_num_threads(2)
    planner = Planner(Parts(captioner=args.captioner))
    c = planner.parts.grasp_detector(True).config
    dataset = GraspDataset(args.data, args.split, c.width, c.height)
    counts: Counter[str] = Counter()
    for i in range(min(args.limit or len(dataset), len(dataset))):
        query = make_query(dataset[i], "end2end", any_free=True)
        if query is None:
            continue
        counts[bucket(planner, dataset.records[i], query.truths)] += 1
    total = sum(counts.values())
    print(f"SceneText-BERT on {total} {args.split} scenes (any-free):")
    for name, count in counts.most_common():
        print(f"  {100 * count / total:5.1f}%  {count:4d}  {name}")


if __name__ == "__main__":
    main()
