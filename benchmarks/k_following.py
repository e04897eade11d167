"""How often K-GPN's top-3 grasps all land on the object given as k (the committed sample scenes).

    .venv/bin/python benchmarks/k_following.py [--checkpoint CKPT]

For every sample scene with two or more collision-free objects, each of the first
two is given as k in turn; a query counts when all top-3 grasps lie in its box.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from hitlgrasp.data.grasp_dataset import GraspDataset
from hitlgrasp.models.grasp_detector.io import load_detector
from hitlgrasp.paths import DEFAULT_GRASP_WEIGHTS, SAMPLES
from hitlgrasp.structures.grasp import Grasp

MARGIN = 4.0  # pixels


def inside(grasp: Grasp, box: list[float]) -> bool:
    return box[0] - MARGIN <= grasp.x <= box[2] + MARGIN and box[1] - MARGIN <= grasp.y <= box[3] + MARGIN


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--checkpoint", type=Path, default=DEFAULT_GRASP_WEIGHTS["oracle"])
    parser.add_argument("--data", type=Path, default=SAMPLES / "sim")
    args = parser.parse_args()
    model = load_detector(args.checkpoint)
    data = GraspDataset(args.data, None, model.config.width, model.config.height)
    followed = tried = 0
    for sample in (data[i] for i in range(len(data))):
        free = [p for p in range(len(sample.object_index)) if sample.collision_free[p]]
        if len(free) < 2:
            continue
        for pos in free[:2]:
            box = sample.object_boxes[pos].tolist()
            top = model.predict(sample.image[None], [sample.object_boxes[pos]], top=3)[0]
            tried += 1
            followed += bool(top) and all(inside(p.grasp, box) for p in top)
    print(f"{followed}/{tried} k-queries put all top-3 grasps on the chosen object")


if __name__ == "__main__":
    main()
