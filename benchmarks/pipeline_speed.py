"""One scene through SceneText-BERT (explain, ground, grasp; target 100 ms), the asking robot's check of its
plan with the scene graph (the "graph" signal), and a person's correction re-planned from the cached image
features (ground the new sentence, grasp its box; target 30 ms).

    .venv/bin/python benchmarks/pipeline_speed.py --data data/sim [--threads 2] [--own-grounding-encoder]
        [--own-grounding-box]

By default the grounding model reads the region detector's pyramid, as the pipelines do; with
--own-grounding-encoder it runs its own copy of that encoder.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import torch

from hitlgrasp.data.records import SceneRecords
from hitlgrasp.pipelines.parts import Parts
from hitlgrasp.pipelines.planner import Planner
from hitlgrasp.pipelines.simulated_human import SimulatedHuman


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--split", default="test")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--limit", type=int, default=100)
    parser.add_argument("--own-grounding-encoder", action="store_true")
    parser.add_argument("--own-grounding-box", action="store_true",
                        help="the grounding model's own box, not chosen among the detector's regions")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    planner = Planner(Parts(share_encoder=not args.own_grounding_encoder, grounding_regions=not args.own_grounding_box))
    records = SceneRecords(args.data, args.split)
    scene_times, graph_times, replan_times = [], [], []
    for i in range(min(args.limit, len(records))):
        record = records[i]
        image = record.load_image()
        planner.parts.grounder("bert").model._text_cache.clear()
        start = time.perf_counter()
        plan = planner.scene_text(planner.features(image), "bert")
        scene_times.append(time.perf_counter() - start)
        scene = planner.features(image)
        own = planner.scene_text(scene, "bert")
        start = time.perf_counter()
        planner.graph_score(scene, own.box)
        graph_times.append(time.perf_counter() - start)
        correction = SimulatedHuman(record).correction()
        if correction is None or correction.text is None:
            continue
        planner.parts.grounder("bert").model._text_cache.clear()  # a new sentence: its text encoding counts
        start = time.perf_counter()
        planner.replan(scene, correction.text, "bert")
        replan_times.append(time.perf_counter() - start)
        del plan
    scene_times, graph_times, replan_times = scene_times[1:], graph_times[1:], replan_times[1:]  # warm-up calls
    print(f"SceneText-BERT: median {1000 * statistics.median(scene_times):.1f} ms per scene (p90 "
          f"{1000 * sorted(scene_times)[int(0.9 * (len(scene_times) - 1))]:.1f}); the scene-graph check: median "
          f"{1000 * statistics.median(graph_times):.1f} ms; a correction's re-plan from "
          f"cached features: median {1000 * statistics.median(replan_times):.1f} ms; {len(scene_times)} scenes, "
          f"{args.threads} threads")


if __name__ == "__main__":
    main()
