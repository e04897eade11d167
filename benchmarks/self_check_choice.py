"""How the robot's self-check (pipelines/self_check.py) was chosen: per scene, the captioner's best explanations,
each grounded with BERT's file and grasped as a re-plan would, how graspable the scene graphs find each one's
object, whether the person finds it wrong, and whether its top grasp is right (any-free); then R@1 of every rule
"say the first of the N best whose object is at least T graspable, else the most graspable", alone and with the
person's corrections, on the scenes of every file pooled.

    .venv/bin/python benchmarks/self_check_choice.py collect --data data/sim --split val --out runs/self_check_val.jsonl
    .venv/bin/python benchmarks/self_check_choice.py collect --data data/sim_seed101 --split train \\
        --out runs/self_check_s101.jsonl
    .venv/bin/python benchmarks/self_check_choice.py choose runs/self_check_val.jsonl runs/self_check_s101.jsonl \\
        [--write configs/self_check.json]

``collect`` reads the committed parts and the scene graphs of ``configs/ask.json`` (``--graph`` to name others),
and keeps each file's graspability as well as their mean, so that ``choose --graph`` can score the mean of any of
those files (by default the files of the committed ``configs/self_check.json``). ``choose`` keeps the rule with
the best pooled mean of the two R@1s, the robot alone and with the person: a check that helps the robot alone but
costs the person's corrections more trades one pipeline for another. The person's correction does not depend on
which explanation the robot said (it describes the scene's target object), so it is grounded once per scene.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch

from hitlgrasp.commands.experiment import default_ask_policy
from hitlgrasp.data.grasp_dataset import GraspDataset
from hitlgrasp.evaluation.grasp_eval import make_query
from hitlgrasp.pipelines.parts import Parts
from hitlgrasp.pipelines.planner import Plan, Planner, graph_stems
from hitlgrasp.pipelines.self_check import SelfCheck, load_self_check
from hitlgrasp.pipelines.simulated_human import SimulatedHuman
from hitlgrasp.structures.grasp import matches_any

BEAMS = (2, 3, 4)
THRESHOLDS = (0.5, 0.7, 0.8, 0.85, 0.9, 0.93, 0.95, 0.96, 0.97, 0.98, 0.99)


def top_right(plan: Plan, truths: list) -> bool:
    return bool(plan.grasps) and matches_any(plan.grasps[0].grasp, truths)


def collect(data: Path, split: str, out: Path, graphs: tuple[str, ...], beams: int, limit: int | None) -> None:
    if out.exists():
        raise SystemExit(f"{out} exists; remove it first")
    planner = Planner(Parts(), self_check=SelfCheck())
    stems = graph_stems(graphs)
    c = planner.parts.grasp_detector(True).config
    dataset = GraspDataset(data, split, c.width, c.height)
    with out.open("w") as f:
        for i in range(min(limit or len(dataset), len(dataset))):
            query, record = make_query(dataset[i], "end2end", any_free=True), dataset.records[i]
            if query is None:
                continue
            scene = planner.features(record.load_image())
            person = SimulatedHuman(record, 1.0, 0, "human")

            rows = []
            for caption in scene.captions()[:beams]:
                plan = planner.replan(scene, caption.text, "bert")
                each = {name: planner.graph_score(scene, plan.box, (stem,)) for name, stem in zip(graphs, stems)}
                covered = {name: planner.covered_score(scene, plan.box, (stem,)) for name, stem in zip(graphs, stems)}
                rows.append({"text": caption.text, "graph": planner.graph_score(scene, plan.box, stems),
                             "graph_by_file": each, "covered_by_file": covered, "hit": top_right(plan, query.truths),
                             "wrong": person.is_wrong(caption.text)})
            correction = person.correction()
            corrected = (top_right(planner.replan(scene, correction.text, "bert"), query.truths)
                         if correction is not None and correction.text is not None else None)
            f.write(json.dumps({"image_id": record.image_id, "beams": rows, "corrected_hit": corrected}) + "\n")


def graspability(beam: dict, graphs: tuple[str, ...]) -> float:
    """The mean graspability of a beam's object by the files ``graphs`` (as collected, when the file has no
    figure per file or ``graphs`` is empty)."""
    each = beam.get("graph_by_file", {})
    if not graphs or not all(name in each for name in graphs):
        return beam["graph"]
    return sum(each[name] for name in graphs) / len(graphs)


def scores(scenes: list[dict], check: SelfCheck) -> tuple[float, float]:
    """R@1 of the robot alone and with every wrong explanation corrected, under ``check``."""
    own = fixed = 0
    for scene in scenes:
        beams = scene["beams"]
        graphs = [graspability(beam, check.graphs) for beam in beams]
        said = beams[check.choose(graphs.__getitem__, len(beams))]
        corrected = said["hit"] if scene["corrected_hit"] is None else scene["corrected_hit"]
        own += said["hit"]
        fixed += corrected if said["wrong"] else said["hit"]
    return 100.0 * own / len(scenes), 100.0 * fixed / len(scenes)


def choose(files: list[Path], write: Path | None, graphs: tuple[str, ...]) -> None:
    runs = {f: [json.loads(line) for line in f.read_text().splitlines()] for f in files}
    pooled = [s for scenes in runs.values() for s in scenes]
    checks = [SelfCheck()] + [SelfCheck(n, t, graphs) for n in BEAMS for t in THRESHOLDS]
    results = []
    for check in checks:
        each = [scores(scenes, check) for scenes in runs.values()]
        results.append((scores(pooled, check), each, check))
        print(f"beams {check.beams} threshold {check.threshold:.2f}: pooled R@1 {results[-1][0][0]:.2f} "
              f"(with the person {results[-1][0][1]:.2f}); " +
              "; ".join(f"{f.name} {own:.1f} / {fixed:.1f}" for f, (own, fixed) in zip(runs, each)))
    (own, fixed), _, best = max(results, key=lambda r: r[0][0] + r[0][1])
    print(f"chosen: beams {best.beams}, threshold {best.threshold}: pooled R@1 {own:.2f}, with the person "
          f"{fixed:.2f}, on {len(pooled)} scenes")
    if write:
        write.write_text(json.dumps({"beams": best.beams, "threshold": best.threshold, "graphs": list(best.graphs),
                                     "chosen_on": [str(f) for f in files], "R@1": own,
                                     "with_the_person_R@1": fixed}, indent=1) + "\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    gather = sub.add_parser("collect")
    gather.add_argument("--data", type=Path, required=True)
    gather.add_argument("--split", default="val")
    gather.add_argument("--out", type=Path, required=True)
    gather.add_argument("--beams", type=int, default=max(BEAMS))
    gather.add_argument("--limit", type=int)
    for command in (gather, pick := sub.add_parser("choose")):
        command.add_argument("--graph", action="append", help="a scene-graph file (default: configs/ask.json's)")
        command.add_argument("--threads", type=int, default=2)
    pick.add_argument("files", type=Path, nargs="+")
    pick.add_argument("--write", type=Path)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    # collect reads every file the asking robot reads; choose, by default, the files the committed check reads
    committed = load_self_check().graphs if args.command == "choose" else ()
    graphs = tuple(args.graph or committed or default_ask_policy().graphs)
    if args.command == "collect":
        collect(args.data, args.split, args.out, graphs, args.beams, args.limit)
    else:
        choose(args.files, args.write, graphs)


if __name__ == "__main__":
    main()
