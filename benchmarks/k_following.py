"""How often K-GPN's top-3 grasps all land on the object given as k (the committed sample scenes).

    .venv/bin/python benchmarks/k_following.py [--checkpoint CKPT] [--data DIR]

See :func:`hitlgrasp.evaluation.grasp_eval.k_following` for what counts.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from hitlgrasp.data.grasp_dataset import GraspDataset
from hitlgrasp.evaluation.grasp_eval import k_following
from hitlgrasp.paths import DEFAULT_GRASP_WEIGHTS, SAMPLES
from hitlgrasp.registry import load


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--checkpoint", type=Path, default=DEFAULT_GRASP_WEIGHTS["oracle"])
    parser.add_argument("--data", type=Path, default=SAMPLES / "sim")
    args = parser.parse_args()
    loaded = load(args.checkpoint)
    model, config = loaded.model, loaded.config
    data = GraspDataset(args.data, None, config.model.width, config.model.height)
    followed, tried = k_following(model, (data[i] for i in range(len(data))), flip_test=config.eval.flip_test)
    print(f"{followed}/{tried} k-queries put all top-3 grasps on the chosen object")


if __name__ == "__main__":
    main()
