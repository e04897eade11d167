"""Choose a grounding model's region-choice weights and threshold again on val, without retraining its head.

    .venv/bin/python benchmarks/region_weights.py --data data/sim [--encoder bert|transformer | --checkpoint CKPT]
        [--set model.region_choice.every_class=true ...]
        [--prototype-weights 0 0.5 1 ... --queries data/sim_dev_val.jsonl]

The region-choice stage (``train.stage "region_choice"``) trains the sentence head and then searches the
weights on every val sentence; a change to how the regions are read (such as ``every_class``) changes
only the second half, which this reruns with the same search. With ``--prototype-weights`` it runs that
search once for each ``model.region_choice.prototype_weight`` (an inference setting of the word reader) and
also scores a val-side query file (people's own phrasing, ``hitlgrasp data heldout-queries --phrasing
dev``) with each one's chosen settings. It keeps the weight with the best mean of the stage's score and the
query file's (acc@0.5 + absent rejected) / 2, and prints the ``hitlgrasp export --set`` line that writes
the choice into a file.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch

from hitlgrasp.config import load_run_config
from hitlgrasp.data.grounding_dataset import GroundingDataset
from hitlgrasp.models.grounding.registration import evaluate
from hitlgrasp.models.grounding.training import GroundingTask
from hitlgrasp.paths import DEFAULT_GROUNDING_WEIGHTS
from hitlgrasp.registry import EvalRequest, load

CHOSEN = ("subject_weight", "pair_weight", "found_weight", "threshold")
QUERY_KEYS = ("acc@0.5", "rejected_absent", "rejected_present")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--encoder", choices=sorted(DEFAULT_GROUNDING_WEIGHTS), default="bert")
    parser.add_argument("--checkpoint", type=Path, default=None)
    parser.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE")
    parser.add_argument("--prototype-weights", type=float, nargs="+", default=None)
    parser.add_argument("--queries", type=Path, default=None, help="a val-side query file scored for each choice")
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
    weights = args.prototype_weights or [m.region_choice.prototype_weight]
    runs = []
    for weight in weights:
        if args.prototype_weights:  # a file without the word reader has no prototype weight to change
            model.set_prototype_weight(weight)
            task.config = task.config.model_copy(update={"model": model.config})
        metrics = task.validate(model)
        model.config = task.config.model
        row = {"prototype_weight": weight} | {k: round(v, 4) for k, v in metrics.items()}
        value = metrics["val_score"]
        if args.queries is not None:
            report = evaluate(model, task.config, EvalRequest(args.data, "val", options={
                "queries": args.queries, "phrasing": "all", "encoder": None}, progress=False))
            row |= {f"queries {k}": report.metrics[k] for k in QUERY_KEYS}
            value = (value + (report.metrics["acc@0.5"] + report.metrics["rejected_absent"]) / 2) / 2
        runs.append((value, row, task.config.model.region_choice))
        print(json.dumps(row | {"choice_value": round(value, 4)}), flush=True)
    _, row, choice = max(runs, key=lambda run: run[0])
    sets = " ".join(f"--set model.region_choice.{k}={getattr(choice, k)}" for k in ("prototype_weight", *CHOSEN))
    extra = " ".join(f"--set {s}" for s in args.set)
    print(f"chosen: {json.dumps(row)}")
    print(f"hitlgrasp export {checkpoint} --out {checkpoint} {extra} {sets} --force")


if __name__ == "__main__":
    main()
