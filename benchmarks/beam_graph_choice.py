"""Pilot: would the explanation be right more often if the robot chose, among its captioner's final beams,
the one whose subject the scene graph finds graspable?

Each beam's value is the committed rule's (log-probability + support_weight x log of the named pair's
detection scores, over the pairs of detected regions its relation can hold between) plus ``g`` x log of
the scene graph's graspability of the pair's subject region. It prints the share of images whose chosen
beam the sentence checker finds right (the captioner's `accuracy`) for each ``g`` (0: the committed
rule), and the share where some beam is right (what any choice among the beams can reach).

    .venv/bin/python benchmarks/beam_graph_choice.py --data data/sim [--split val] [--limit N]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import torch

from hitlgrasp.data.records import SceneRecords
from hitlgrasp.evaluation.caption_eval import judge
from hitlgrasp.models.captioner.region_check import backing, final_beams
from hitlgrasp.models.region_detector.inputs import region_inputs
from hitlgrasp.models.region_detector.model import Regions
from hitlgrasp.models.scene_graph.inference import GraphNodes, graspable_nodes, node_figure_at
from hitlgrasp.pipelines.parts import Parts

WEIGHTS = (0.0, 0.5, 1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 20.0)
FLOOR = 1e-3  # a subject the graph does not see counts as barely graspable, not impossible

Beam = tuple[float, list[tuple[float, float]], bool]  # log-probability, (pair support, graspability), right


def backed_pairs(text: str, regions: Regions, min_score: float, graph: GraphNodes) -> list[tuple[float, float]]:
    """(product of the two detection scores, graspability of the subject) for each pair of detected regions
    that bears the sentence out (region_check.backing)."""
    found = backing(text, regions, min_score)
    return [(float(found.scores[s] * found.scores[o]),
             node_figure_at(graph.boxes, graph.graspable, found.boxes[s].tolist())) for s, o in found.pairs]


def choose(beams: list[Beam], support_weight: float, g: float) -> int:
    best, best_value = 0, -math.inf
    for i, (log_probability, pairs, _) in enumerate(beams):
        if pairs:
            value = log_probability + max(support_weight * math.log(support) + g * math.log(max(grasp, FLOOR))
                                          for support, grasp in pairs)
            if value > best_value:
                best, best_value = i, value
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--split", default="val")
    parser.add_argument("--limit", type=int, default=None)
    args = parser.parse_args()
    parts = Parts()
    explainer, graph_model = parts.explainer(), parts.scene_graph_model()
    captioner, c, d = explainer.captioner, explainer.captioner.config, explainer.detector.config
    records = SceneRecords(args.data, args.split)
    images: list[list[Beam]] = []
    with torch.inference_mode():
        for i in range(min(args.limit or len(records), len(records))):
            record = records[i]
            regions = explainer.regions(record.load_image())
            beams, read = (x[0] for x in final_beams(captioner, [region_inputs(regions, d.width, d.height,
                                                                               c.class_features)], [regions]))
            graph = graspable_nodes(graph_model, regions, d.width, d.height)
            images.append([(b.log_probability, backed_pairs(b.text, read, c.region_min_score, graph),
                            judge(b.text, record)[0]) for b in beams])
    n = len(images)
    for g in WEIGHTS:
        right = sum(beams[choose(beams, c.support_weight, g)][2] for beams in images)
        print(f"graph weight {g:g}: explanation right {100 * right / n:.1f}% of {n} images")
    print(f"some beam right: {100 * sum(any(b[2] for b in beams) for beams in images) / n:.1f}%")


if __name__ == "__main__":
    main()
