"""Choose a grounding model's region-choice weights and threshold again on val, without retraining its head.

    .venv/bin/python benchmarks/region_weights.py --data data/sim [--encoder bert|transformer | --checkpoint CKPT]
        [--set model.region_choice.every_class=true ...]

The region-choice stage (``train.stage "region_choice"``) trains the sentence head and then searches the
weights on every val sentence; a change to how the regions are read (such as ``every_class``) changes
only the second half, which this reruns with the same search. It prints the chosen settings and the val
metrics they give, and the ``hitlgrasp export --set`` line that writes them into a file.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch

from hitlgrasp.config import load_run_config
from hitlgrasp.data.grounding_dataset import GroundingDataset
from hitlgrasp.models.grounding.training import GroundingTask
from hitlgrasp.paths import DEFAULT_GROUNDING_WEIGHTS
from hitlgrasp.registry import load

CHOSEN = ("subject_weight", "pair_weight", "found_weight", "threshold")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--encoder", choices=sorted(DEFAULT_GROUNDING_WEIGHTS), default="bert")
    parser.add_argument("--checkpoint", type=Path, default=None)
    parser.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE")
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    checkpoint = args.checkpoint or DEFAULT_GROUNDING_WEIGHTS[args.encoder]
    loaded = load(checkpoint)
    if loaded.config.model.region_choice is None:
        raise SystemExit(f"{checkpoint} has no region choice")
    overrides = [*args.set, 'train.stage="region_choice"', "train.validation_images=null"]
    config = load_run_config(type(loaded.config), base=loaded.config.model_dump(mode="json"), overrides=overrides)
    model = loaded.model
    model.config = config.model
    m = config.model
    task = GroundingTask(config, GroundingDataset(args.data, "val", m.width, m.height))
    metrics = task.validate(model)
    choice = task.config.model.region_choice
    print(json.dumps({k: round(v, 4) for k, v in metrics.items()}))
    sets = " ".join(f"--set model.region_choice.{k}={getattr(choice, k)}" for k in CHOSEN)
    extra = " ".join(f"--set {s}" for s in args.set)
    print(f"hitlgrasp export {checkpoint} --out {checkpoint} {extra} {sets} --force")


if __name__ == "__main__":
    main()
