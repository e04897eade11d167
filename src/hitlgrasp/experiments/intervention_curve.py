"""F1 of SceneText-BERT and SceneText-Interv-BERT at intervention rates 0 to 100% (the paper's Figure "dev").

The robot's plan and the person's corrected plan are made once per scene; at rate r the person steps in on
the scenes whose seeded draw is below r and whose explanation is wrong, so the curve costs one pass.
"""

from __future__ import annotations

from pathlib import Path

from hitlgrasp.data.grasp_dataset import GraspDataset
from hitlgrasp.evaluation.grasp_eval import make_query
from hitlgrasp.evaluation.metrics import recall_precision
from hitlgrasp.pipelines.planner import Planner
from hitlgrasp.pipelines.simulated_human import SimulatedHuman

RATES = (0.0, 0.25, 0.5, 0.75, 1.0)


def f1(precision: float, recall: float) -> float:
    return 0.0 if precision + recall == 0 else 2 * precision * recall / (precision + recall)


def intervention_curve(planner: Planner, data: Path, split: str, k: int = 5, seed: int = 0,
                       protocol: str = "any-free", limit: int | None = None, progress: bool = True) -> dict:
    from tqdm import tqdm

    c = planner.parts.grasp_detector(True).config
    dataset = GraspDataset(data, split, c.width, c.height)
    count = min(limit or len(dataset), len(dataset))
    scenes = []  # (draw, own grasps, corrected grasps or None, truths)
    for i in tqdm(range(count), desc=f"intervention curve on {split}", disable=not progress, leave=False):
        sample, record = dataset[i], dataset.records[i]
        query = make_query(sample, "end2end", any_free=True) if protocol == "any-free" else make_query(sample,
                                                                                                       "oracle")
        if query is None:
            continue
        scene = planner.features(record.load_image())
        human = SimulatedHuman(record, 1.0, seed, "human")
        own = planner.scene_text(scene, "bert")
        fixed = planner.intervened(scene, "bert", human)
        scenes.append((human.draw, [g.grasp for g in own.grasps], [g.grasp for g in fixed.grasps] if fixed.corrected
                       else None, query.truths))
    if not scenes:
        raise ValueError("no scene of this split has a collision-free object with grasps")
    truths = [s[3] for s in scenes]
    own_metrics = recall_precision([s[1] for s in scenes], truths)
    rows = []
    for rate in RATES:
        chosen = [fixed if fixed is not None and draw < rate else own for draw, own, fixed, _ in scenes]
        m = recall_precision(chosen, truths)
        rows.append({"rate": rate, "SceneText-BERT": round(f1(own_metrics[f"P@{k}"], own_metrics[f"R@{k}"]), 2),
                     "SceneText-Interv-BERT": round(f1(m[f"P@{k}"], m[f"R@{k}"]), 2),
                     "corrected_percent": round(100.0 * sum(f is not None and d < rate for d, _, f, _ in scenes)
                                                / len(scenes), 2)})
    return {"k": k, "protocol": protocol, "scenes": len(scenes), "split": split, "rows": rows}


def curve_markdown(result: dict) -> str:
    k = result["k"]
    lines = [f"F1@{k} (from P@{k} and R@{k}) against the intervention rate, {result['scenes']} scenes of "
             f"{result['split']}, protocol {result['protocol']}", "",
             "| intervention rate | SceneText-BERT | SceneText-Interv-BERT | scenes corrected |", "|---|---|---|---|"]
    for row in result["rows"]:
        lines.append(f"| {row['rate']:.0%} | {row['SceneText-BERT']:.1f} | {row['SceneText-Interv-BERT']:.1f} | "
                     f"{row['corrected_percent']:.1f}% |")
    return "\n".join(lines) + "\n"
