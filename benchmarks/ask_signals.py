"""Which confidence should the asking robot read? Offline, from one Table 1 run's per-scene outcomes.

    .venv/bin/python benchmarks/ask_signals.py runs/table1_val/table1.json

For each signal (and products of signals) it prints R@1 when the robot asks on the least confident 10, 20,
25, 30 and 50% of scenes, and the share it must ask to come within 1 point of full intervention. A
logistic combination of the signals' logarithms, predicting whether the robot's own plan succeeds, is
scored by two-fold cross-validation on the same run (each half ranked by the model fitted on the other
half), so that its figure is not fitted to the scenes it ranks. Run it on val: choosing on test would make
test a second val.
"""

from __future__ import annotations

import argparse
import json
import math
import random
from pathlib import Path

import torch

from hitlgrasp.evaluation.logistic import fit_logistic

SIGNALS = ("caption_score", "grounding_score", "grasp_score", "graph_score")
SHARES = (0.1, 0.2, 0.25, 0.3, 0.5)


def r_at_1(scenes: list[dict], order: list[int], asked: int) -> float:
    chosen = set(order[:asked])
    hits = sum(s["R@1_corrected"] if i in chosen else s["R@1_own"] for i, s in enumerate(scenes))
    return 100.0 * hits / len(scenes)


def curve_summary(scenes: list[dict], confidence: list[float], full: float) -> str:
    order = sorted(range(len(scenes)), key=lambda i: confidence[i])
    points = [f"{r_at_1(scenes, order, round(q * len(scenes))):.1f}" for q in SHARES]
    needed = next(100.0 * n / len(scenes) for n in range(len(scenes) + 1) if r_at_1(scenes, order, n) >= full - 1)
    return " / ".join(points) + f"; within 1 point at {needed:.0f}% asked"


def features(scene: dict) -> list[float]:
    return [math.log(max(float(scene[k] or 0.0), 1e-4)) for k in SIGNALS]


def fit(rows: list[list[float]], targets: list[float], decay: float = 1e-2) -> torch.Tensor:
    """Logistic regression weights (bias last), L2-regularised, by L-BFGS."""
    return fit_logistic(torch.tensor(rows), torch.tensor(targets), decay, max_iter=200)


def cross_validated(scenes: list[dict], seed: int = 0) -> list[float]:
    """Each scene's predicted success, from the model fitted on the other half."""
    fold = [i % 2 for i in range(len(scenes))]
    random.Random(seed).shuffle(fold)
    predicted = [0.0] * len(scenes)
    for held in (0, 1):
        train = [i for i, f in enumerate(fold) if f != held]
        w = fit([features(scenes[i]) for i in train], [float(scenes[i]["R@1_own"]) for i in train])
        for i, f in enumerate(fold):
            if f == held:
                predicted[i] = float(torch.tensor([*features(scenes[i]), 1.0]) @ w)
    return predicted


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("table1", type=Path, help="table1.json of `hitlgrasp experiment table1`")
    args = parser.parse_args()
    result = json.loads(args.table1.read_text())
    scenes = result["scenes_detail"]
    if not scenes or scenes[0].get("graph_score") is None:
        raise SystemExit(f"{args.table1} has no graph_score per scene: rerun the experiment")
    full = 100.0 * sum(s["R@1_corrected"] for s in scenes) / len(scenes)
    perfect = sum(s["R@1_corrected"] and not s["R@1_own"] for s in scenes)
    print(f"{len(scenes)} scenes; R@1 own {100.0 * sum(s['R@1_own'] for s in scenes) / len(scenes):.1f}, "
          f"with full intervention {full:.1f}; a perfect asker asks {100.0 * perfect / len(scenes):.1f}%")
    print("R@1 asking " + " / ".join(f"{q:.0%}" for q in SHARES) + " of scenes:")
    for k in SIGNALS:
        print(f"  {k}: {curve_summary(scenes, [float(s[k] or 0.0) for s in scenes], full)}")
    for a, b in (("grounding_score", "graph_score"), ("grasp_score", "graph_score")):
        product = [float(s[a] or 0.0) * float(s[b] or 0.0) for s in scenes]
        print(f"  {a} x {b}: {curve_summary(scenes, product, full)}")
    print(f"  logistic, two-fold cross-validated: {curve_summary(scenes, cross_validated(scenes), full)}")
    w = fit([features(s) for s in scenes], [float(s["R@1_own"]) for s in scenes])
    print("  logistic weights on all scenes: " + ", ".join(f"{k} {v:.3f}" for k, v in zip([*SIGNALS, "bias"], w)))


if __name__ == "__main__":
    main()
