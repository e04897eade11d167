"""How the robot's relation check (models/captioner/relation_check.py) was chosen: per image, the captioner's beams
in the order the robot would say them without the check, each with what the sentence checker says of it (right:
true with a collision-free subject; subject: collision-free subject; graspable: right, and its subject has labelled
grasps) and the scene graphs' mean probability of its relation over the region pairs that bear it out; then every
rule "say the first of the N best whose relation the graphs give at least T, else the first", scored on the images
of every file pooled.

    .venv/bin/python benchmarks/relation_check_choice.py collect --data data/sim --split val \\
        --out runs/relation_val.jsonl
    .venv/bin/python benchmarks/relation_check_choice.py collect --data data/sim_seed101 --split train --limit 1000 \\
        --out runs/relation_s101.jsonl
    .venv/bin/python benchmarks/relation_check_choice.py choose runs/relation_val.jsonl runs/relation_s101.jsonl

``collect`` reads the committed detector and captioner with its relation check turned off, and the scene graphs of
``configs/ask.json`` (``--graph`` to name others). ``choose`` keeps the rule with the best pooled "graspable"
share, the explanations a plan can be made from (the beam ranker's label is of that kind), the fewest beams among
equals; it prints the export setting.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch

from hitlgrasp.commands.experiment import default_ask_policy
from hitlgrasp.data.records import SceneRecords
from hitlgrasp.evaluation.caption_eval import graspable_right, judge
from hitlgrasp.models.captioner.config import RelationCheck
from hitlgrasp.models.captioner.relation_check import graph_models, read_graphs, relation_support
from hitlgrasp.pipelines.parts import Parts

BEAMS = (1, 2, 3, 4, 5, 6, 8)
THRESHOLDS = (0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9)
LABELS = ("right", "subject", "graspable")


def collect(data: Path, split: str, out: Path, graphs: tuple[str, ...], limit: int | None) -> None:
    if out.exists():
        raise SystemExit(f"{out} exists; remove it first")
    explainer = Parts().explainer()
    c, d = explainer.captioner.config, explainer.detector.config
    explainer.captioner.config = c.model_copy(update={"relation_check": None})
    check = RelationCheck(beams=1, threshold=0.0, graphs=graphs, width=d.width, height=d.height)
    models = graph_models(check, c.detector_sha256)
    records = SceneRecords(data, split)
    with out.open("w") as f, torch.inference_mode():
        for i in range(min(limit or len(records), len(records))):
            record = records[i]
            regions = explainer.regions(record.load_image())
            nodes = read_graphs(check, models, regions)
            beams = []
            for beam in explainer.captions(regions):
                right, subject = judge(beam.text, record)
                beams.append({"text": beam.text, "right": right, "subject": subject,
                              "graspable": graspable_right(beam.text, record),
                              "support": relation_support(beam.text, regions, nodes, c.region_min_score)})
            f.write(json.dumps({"image_id": record.image_id, "beams": beams}) + "\n")


def said(beams: list[dict], count: int, threshold: float) -> dict:
    return next((b for b in beams[:count] if b["support"] >= threshold), beams[0])


def choose(files: list[Path]) -> None:
    sets = [[json.loads(line)["beams"] for line in f.read_text().splitlines()] for f in files]
    images = [beams for s in sets for beams in s]
    results = []
    for count in BEAMS:
        for threshold in THRESHOLDS:
            shares = {k: 100 * sum(said(b, count, threshold)[k] for b in images) / len(images) for k in LABELS}
            per_file = [100 * sum(said(b, count, threshold)["graspable"] for b in s) / len(s) for s in sets]
            results.append((round(shares["graspable"], 6), -count, threshold, shares, per_file))
            line = " / ".join(f"{shares[k]:.1f}" for k in LABELS)
            print(f"{count} beams, at least {threshold}: right / subject / graspable {line}; graspable by file "
                  + ", ".join(f"{v:.1f}" for v in per_file))
    _, count, threshold, shares, _ = max(results)
    print(f"chosen: {-count} beams, at least {threshold} (graspable {shares['graspable']:.2f}% of "
          f"{len(images)} images; 1 beam, no check: {results[0][3]['graspable']:.2f}%)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = parser.add_subparsers(dest="command", required=True)
    c = commands.add_parser("collect")
    c.add_argument("--data", type=Path, required=True)
    c.add_argument("--split", default="val")
    c.add_argument("--out", type=Path, required=True)
    c.add_argument("--limit", type=int)
    c.add_argument("--graph", action="append", help="a scene-graph file in weights/ (repeatable)")
    s = commands.add_parser("choose")
    s.add_argument("files", type=Path, nargs="+")
    args = parser.parse_args()
    if args.command == "collect":
        collect(args.data, args.split, args.out, tuple(args.graph or default_ask_policy().graphs), args.limit)
    else:
        choose(args.files)


if __name__ == "__main__":
    main()
