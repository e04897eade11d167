"""The asking robot's operating point chosen on the scenes of several Table 1 runs pooled.

    .venv/bin/python benchmarks/ask_pooled.py RUN/table1.json [RUN2/table1.json ...] [--steps 100] [--write FILE]
    .venv/bin/python benchmarks/ask_pooled.py RUN/table1.json [...] --at configs/ask.json   # each run at that point

On val's 461 scenes the point "within 1 point of R@1 with full intervention, asking least" moves by several
points of the share asked from one set of scenes to another (docs/table1.md, twenty-sixth session). Each run's
``scenes_detail`` holds every scene's signals and whether SceneText-BERT succeeds without and with the person;
this pools them (runs of one stack on different scenes: val and a fresh seed's root) and chooses as
``hitlgrasp experiment table1 --split val`` does, on a finer curve (the share asked in steps of 1%, not 5%: the
pooled scenes are many). ``--tolerance`` (points, 1 by default) is how close to full intervention the point must
come on the pooled scenes. A point chosen right at 1 point fell short on two of the four sets left out of the
choice in turn (docs/table1.md, thirty-seventh and thirty-ninth sessions); a smaller one buys a margin for more
scenes asked. The committed file keeps 1. ``--write`` writes the choice in ``configs/ask.json``'s form.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from hitlgrasp.experiments.table1 import best_policy, curve_of, operating_point
from hitlgrasp.pipelines.ask import SIGNALS
from hitlgrasp.pipelines.planner import signal_value


def signal_of(scene: dict, name: str) -> float:
    """A scene's confidence by one signal, as ``Plan.signal`` computes it."""
    return signal_value(name, scene["caption_score"], scene["grounding_score"], scene["grasp_score"],
                        scene["graph_score"], scene["covered_score"])


def report_at(policy: dict, paths: list[Path], runs: list[dict]) -> None:
    """Each run's share asked and R@1 when asking below ``policy``'s threshold of its signal."""
    for path, run in zip(paths, runs):
        scenes = run["scenes_detail"]
        asked = [signal_of(s, policy["signal"]) < policy["threshold"] for s in scenes]
        hits = [s["R@1_corrected"] if ask else s["R@1_own"] for s, ask in zip(scenes, asked)]
        full = 100.0 * sum(s["R@1_corrected"] for s in scenes) / len(scenes)
        print(f"{path}: {len(scenes)} scenes, asks {100.0 * sum(asked) / len(scenes):.1f}% for R@1 "
              f"{100.0 * sum(hits) / len(hits):.2f} (every wrong explanation corrected: {full:.2f})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("runs", type=Path, nargs="+", help="table1.json files")
    parser.add_argument("--steps", type=int, default=100, help="points of the curve (100: 1%% steps)")
    parser.add_argument("--tolerance", type=float, default=1.0,
                        help="points of R@1 below full intervention the chosen point may be on the pooled scenes")
    parser.add_argument("--write", type=Path, help="write the chosen policy here (configs/ask.json's form)")
    parser.add_argument("--at", type=Path, help="report each run at this policy (configs/ask.json's form) instead")
    args = parser.parse_args()
    runs = [json.loads(run.read_text()) for run in args.runs]
    if args.at:
        report_at(json.loads(args.at.read_text()), args.runs, runs)
        return
    graphs = {tuple(run["ask_policy"].get("graphs", ())) for run in runs}
    if len(graphs) > 1:
        raise SystemExit(f"the runs' graph signals read different scene graphs ({sorted(graphs)}): pool one stack's")
    scenes = [s for run in runs for s in run["scenes_detail"]]
    old = [str(path) for path, run in zip(args.runs, runs) if "covered_score" not in run["scenes_detail"][0]]
    if old:
        raise SystemExit(f"{', '.join(old)} predate the covered signal (no covered_score per scene): run them again")
    own, fixed = [s["R@1_own"] for s in scenes], [s["R@1_corrected"] for s in scenes]
    full = 100.0 * sum(fixed) / len(fixed)
    points = {name: operating_point(curve_of([signal_of(s, name) for s in scenes], own, fixed, args.steps), full,
                                    args.tolerance)
              for name in SIGNALS}
    print(f"{len(scenes)} scenes; SceneText-BERT R@1 {100.0 * sum(own) / len(own):.2f}, with every wrong "
          f"explanation corrected {full:.2f}")
    for name, point in points.items():
        print(f"  {name:17s} asks {point['asked_percent']:5.1f}% for R@1 {point['R@1']:.2f} "
              f"(threshold {point['threshold']:.4f})")
    policy = best_policy(points)
    point = points[policy.signal]
    print(f"chosen: {policy.signal} below {policy.threshold:.4f}, asking {point['asked_percent']:.1f}%")
    if args.write:
        args.write.write_text(json.dumps({
            "signal": policy.signal, "threshold": policy.threshold, "graphs": list(graphs.pop()),
            "chosen_on": [str(r) for r in args.runs], "tolerance": args.tolerance,
            "asked_percent": point["asked_percent"], "R@1": point["R@1"], "full_intervention_R@1": full}, indent=1))


if __name__ == "__main__":
    main()
