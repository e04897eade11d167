"""The paper's Table 1 on generated scenes: every pipeline on one split, a simulated person, the asking robot.

Per scene each pipeline's ranked grasps are scored with the rectangle metric against the grasps of any
collision-free object (protocol ``any-free``) or of the scene's designated target object (``target``).
Besides R@n / P@n the table gives how often the chosen object is collision-free and R@1 on scenes that hold
a stack. The asking robot's curve (R@1 against the share of scenes asked) comes from the same plans:
asking the least confident scenes first.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from torchvision.ops import box_iou

from hitlgrasp.data.grasp_dataset import GraspDataset
from hitlgrasp.data.records import SceneRecord
from hitlgrasp.evaluation.grasp_eval import make_query
from hitlgrasp.evaluation.metrics import recall_precision
from hitlgrasp.pipelines.ask import SIGNALS, AskPolicy
from hitlgrasp.pipelines.planner import Plan, Planner
from hitlgrasp.pipelines.simulated_human import SimulatedHuman
from hitlgrasp.structures.grasp import Grasp

PROTOCOLS = ("any-free", "target")
ROWS = ("End2End", "SceneGraph-Rep", "SceneText-Transformer", "SceneText-BERT", "SceneText-Interv-Oracle",
        "SceneText-Interv-Transformer", "SceneText-Interv-BERT", "SceneText-Interv-Transformer (held-out)",
        "SceneText-Interv-BERT (held-out)", "SceneText-Ask-BERT")
# the paper's Table 1 (its "simulation experiment", on L-VMRD's real VMRD images), R@1 and P@1;
# docs/reference/paper.tex, table "exp1"
PAPER = {"End2End": (42.5, 42.5), "SceneGraph-Rep": (72.2, 73.8), "SceneText-Transformer": (72.2, 72.4),
         "SceneText-BERT": (73.7, 73.9), "SceneText-Interv-Oracle": (77.0, 78.0),
         "SceneText-Interv-Transformer": (75.9, 76.3), "SceneText-Interv-BERT": (76.9, 76.3)}
PAPER_INTERVENED_PERCENT = 21.1


@dataclass
class SceneOutcome:
    """One scene's plans and what scoring needs of its truth."""

    image_id: str
    plans: dict[str, Plan]
    truths: list[Grasp]
    free_boxes: list[list[float]]
    object_boxes: list[list[float]]
    has_stack: bool
    corrected: dict[str, bool] = field(default_factory=dict)


def chosen_object_free(plan: Plan, outcome: SceneOutcome) -> bool:
    """The plan's k overlaps a collision-free object (IoU 0.5); without a k, the top grasp's centre lies in
    the smallest object box that holds it and that object is collision-free."""
    import torch

    if plan.box is not None:
        if not outcome.free_boxes:
            return False
        return bool((box_iou(torch.tensor([plan.box]), torch.tensor(outcome.free_boxes)) >= 0.5).any())
    if not plan.grasps:
        return False
    g = plan.grasps[0].grasp
    holding = [b for b in outcome.object_boxes if b[0] <= g.x <= b[2] and b[1] <= g.y <= b[3]]
    if not holding:
        return False
    smallest = min(holding, key=lambda b: (b[2] - b[0]) * (b[3] - b[1]))
    return smallest in outcome.free_boxes


def scene_plans(planner: Planner, record: SceneRecord, rate: float, seed: int, policy: AskPolicy
                ) -> dict[str, Plan]:
    scene = planner.features(record.load_image())
    human = SimulatedHuman(record, rate, seed, "human")
    heldout = SimulatedHuman(record, rate, seed, "heldout")
    plans = {"End2End": planner.end2end(scene), "SceneGraph-Rep": planner.scene_graph(scene),
             "SceneText-Transformer": planner.scene_text(scene, "transformer"),
             "SceneText-BERT": planner.scene_text(scene, "bert"),
             "SceneText-Interv-Oracle": planner.intervened(scene, "bert", human, oracle=True),
             "SceneText-Interv-Transformer": planner.intervened(scene, "transformer", human),
             "SceneText-Interv-BERT": planner.intervened(scene, "bert", human),
             "SceneText-Interv-Transformer (held-out)": planner.intervened(scene, "transformer", heldout),
             "SceneText-Interv-BERT (held-out)": planner.intervened(scene, "bert", heldout),
             "SceneText-Ask-BERT": planner.ask(scene, SimulatedHuman(record, 1.0, seed, "human"), policy)}
    own = plans["SceneText-BERT"]
    own.extra["right"] = human.is_wrong(own.explanation or "") is False
    planner.check_with_graphs(scene, own, policy, every=True)
    return plans


def outcomes(planner: Planner, data: Path, split: str, protocol: str, rate: float, seed: int,
             policy: AskPolicy, limit: int | None = None, progress: bool = True) -> Iterator[SceneOutcome]:
    """Each scene of the split that has a target, with every pipeline's plan."""
    from tqdm import tqdm

    if protocol not in PROTOCOLS:
        raise ValueError(f"protocol must be one of {PROTOCOLS}")
    c = planner.parts.grasp_detector(True).config
    dataset = GraspDataset(data, split, c.width, c.height)
    count = min(limit or len(dataset), len(dataset))
    for i in tqdm(range(count), desc=f"table 1 on {split}", disable=not progress, leave=False):
        sample, record = dataset[i], dataset.records[i]
        query = make_query(sample, "end2end", any_free=True) if protocol == "any-free" else make_query(sample,
                                                                                                       "oracle")
        if query is None:
            continue
        free = set(record.lvmrd.collision_free)
        yield SceneOutcome(record.image_id, scene_plans(planner, record, rate, seed, policy), query.truths,
                           [list(o.box) for o in record.scene.objects if o.index in free],
                           [list(o.box) for o in record.scene.objects], bool(record.lvmrd.graph.on))


def hits_at_1(outcomes_: list[SceneOutcome], row: str) -> list[bool]:
    from hitlgrasp.structures.grasp import matches_any

    return [bool(o.plans[row].grasps) and matches_any(o.plans[row].grasps[0].grasp, o.truths) for o in outcomes_]


def ask_curve(outcomes_: list[SceneOutcome], signal: str = "product", steps: int = 20) -> list[dict[str, float]]:
    """R@1 when the robot asks on the share q of scenes least confident by ``signal`` (q = 0, 1/steps, ...,
    1), with the threshold that asks exactly those scenes."""
    own, fixed = hits_at_1(outcomes_, "SceneText-BERT"), hits_at_1(outcomes_, "SceneText-Interv-BERT")
    return curve_of([o.plans["SceneText-BERT"].signal(signal) for o in outcomes_], own, fixed, steps)


def curve_of(confidence: list[float], own: list[bool], fixed: list[bool], steps: int = 20) -> list[dict[str, float]]:
    """:func:`ask_curve` from each scene's confidence and whether its plan succeeds without and with asking (the
    scenes of several runs may be pooled)."""
    order = sorted(range(len(confidence)), key=lambda i: confidence[i])
    curve = []
    for step in range(steps + 1):
        asked = set(order[: round(step * len(order) / steps)])
        r1 = sum(fixed[i] if i in asked else own[i] for i in range(len(order))) / max(1, len(order))
        threshold = max((confidence[i] for i in asked), default=0.0)
        curve.append({"asked_percent": 100.0 * len(asked) / max(1, len(order)), "R@1": 100.0 * r1,
                      "threshold": float(threshold) + (1e-9 if asked else 0.0)})
    return curve


def policy_curves(confidence: list[float], own: list[bool], fixed: list[bool]) -> dict[str, list[dict[str, float]]]:
    """In 1% steps, from each scene's confidence and outcomes (as :func:`curve_of` reads them): the curve of the
    asking robot's own signal, and a perfect asker's, which asks first the scenes where only the person's
    correction succeeds (how far the signal is from the best any signal could do)."""
    perfect = [0.0 if f and not o else 1.0 for o, f in zip(own, fixed)]
    return {"committed signal": curve_of(confidence, own, fixed, steps=100),
            "perfect asker": curve_of(perfect, own, fixed, steps=100)}


def operating_point(curve: list[dict[str, float]], full: float, tolerance: float = 1.0) -> dict[str, float]:
    """The point that asks least while staying within ``tolerance`` points of R@1 with full intervention."""
    good = [p for p in curve if p["R@1"] >= full - tolerance]
    return min(good, key=lambda p: p["asked_percent"]) if good else curve[-1]


def best_policy(points: dict[str, dict[str, float]]) -> AskPolicy:
    """The signal whose operating point asks least (then the higher R@1), with that point's threshold."""
    signal = min(points, key=lambda k: (points[k]["asked_percent"], -points[k]["R@1"]))
    return AskPolicy(signal, points[signal]["threshold"])


def table(outcomes_: list[SceneOutcome], protocol: str, rate: float, policy: AskPolicy) -> dict:
    if not outcomes_:
        raise ValueError("no scene of this split has a collision-free object with grasps")
    rows = {}
    for row in ROWS:
        plans = [o.plans[row] for o in outcomes_]
        metrics = recall_precision([[p.grasp for p in plan.grasps] for plan in plans], [o.truths for o in outcomes_])
        stacked = [o for o in outcomes_ if o.has_stack]
        metrics["chosen_free_percent"] = 100.0 * sum(chosen_object_free(p, o) for p, o in zip(plans, outcomes_)
                                                     ) / len(outcomes_)
        metrics["R@1_stacks"] = 100.0 * sum(hits_at_1(stacked, row)) / max(1, len(stacked))
        if row.startswith("SceneText-Interv") or row.startswith("SceneText-Ask"):
            metrics["corrected_percent"] = 100.0 * sum(p.corrected for p in plans) / len(plans)
        if row.startswith("SceneText-Ask"):
            metrics["asked_percent"] = 100.0 * sum(p.asked for p in plans) / len(plans)
        rows[row] = {k: round(v, 2) for k, v in metrics.items()}
    full = rows["SceneText-Interv-BERT"]["R@1"]
    own_hits, fixed_hits = hits_at_1(outcomes_, "SceneText-BERT"), hits_at_1(outcomes_, "SceneText-Interv-BERT")
    curves = {signal: curve_of([o.plans["SceneText-BERT"].signal(signal) for o in outcomes_], own_hits, fixed_hits)
              for signal in SIGNALS}  # as ask_curve draws them, each scene's hits counted once
    points = {signal: operating_point(curve, full) for signal, curve in curves.items()}
    chosen = best_policy(points)
    per_scene = [{"image_id": o.image_id, "caption_score": o.plans["SceneText-BERT"].explanation_score,
                  "grounding_score": o.plans["SceneText-BERT"].grounding_score,
                  "grasp_score": o.plans["SceneText-BERT"].top_grasp_score,
                  "graph_score": o.plans["SceneText-BERT"].graph_score,
                  "covered_score": o.plans["SceneText-BERT"].covered_score,
                  "explanation_right": o.plans["SceneText-BERT"].extra.get("right", False),
                  "R@1_own": own, "R@1_corrected": fixed} for o, own, fixed in zip(outcomes_, own_hits, fixed_hits)]
    wrong = sum(not o.plans["SceneText-BERT"].extra.get("right", False) for o in outcomes_)
    return {"protocol": protocol, "intervention_rate": rate, "scenes": len(outcomes_),
            "stacked_scenes": sum(o.has_stack for o in outcomes_),
            "intervened_percent": rows["SceneText-Interv-BERT"]["corrected_percent"],
            "explanations_wrong_percent": round(100.0 * wrong / len(outcomes_), 2),
            "ask_policy": {"signal": policy.signal, "threshold": policy.threshold, "graphs": list(policy.graphs)},
            "rows": rows,
            "ask_curves": curves, "ask_operating_points": points,
            "ask_policy_curves": policy_curves([o.plans["SceneText-BERT"].signal(policy.signal) for o in outcomes_],
                                               own_hits, fixed_hits),
            "ask_best_policy": {"signal": chosen.signal, "threshold": chosen.threshold}, "scenes_detail": per_scene}


def markdown(result: dict) -> str:
    """The table as Markdown, with the paper's R@1 beside ours."""
    keys = ("R@1", "R@3", "R@5", "R@10", "P@1", "P@3", "P@5", "P@10")
    lines = [f"Table 1 on generated scenes ({result['scenes']} scenes, protocol {result['protocol']}, "
             f"intervention rate {result['intervention_rate']:.0%}; the paper's numbers are on real VMRD+ images)",
             "", "| pipeline | " + " | ".join(keys) + " | chosen object free | R@1 stacks | paper R@1 | paper P@1 |",
             "|---|" + "---|" * (len(keys) + 4)]
    for row, m in result["rows"].items():
        extra = f" (asked {m['asked_percent']:.1f}%)" if "asked_percent" in m else ""
        paper = PAPER.get(row)
        lines.append(f"| {row}{extra} | " + " | ".join(f"{m[k]:.1f}" for k in keys)
                     + f" | {m['chosen_free_percent']:.1f} | {m['R@1_stacks']:.1f} | "
                     + (f"{paper[0]:.1f} | {paper[1]:.1f}" if paper is not None else "- | -") + " |")
    policy, best = result["ask_policy"], result["ask_best_policy"]
    point = result["ask_operating_points"][best["signal"]]
    lines += ["", f"The robot's explanation was wrong in {result['explanations_wrong_percent']:.1f}% of scenes; the "
              f"person corrected {result['intervened_percent']:.1f}% (SceneText-Interv-BERT; the paper: "
              f"{PAPER_INTERVENED_PERCENT}%). "
              f"SceneText-Ask-BERT asks when its {policy['signal']} confidence is below {policy['threshold']:.4g}. "
              f"On this split the point within 1 R@1 of full intervention that asks least reads the "
              f"{best['signal']} confidence and asks {point['asked_percent']:.1f}% (R@1 {point['R@1']:.1f}, "
              f"threshold {point['threshold']:.4g}); by signal: "
              + ", ".join(f"{k} {v['asked_percent']:.0f}%" for k, v in result["ask_operating_points"].items()) + "."]
    curve = {round(p["asked_percent"]): p["R@1"] for p in result["ask_policy_curves"]["committed signal"]}
    perfect_curve = result["ask_policy_curves"]["perfect asker"]
    top = max(p["R@1"] for p in perfect_curve)
    perfect = next(p for p in perfect_curve if p["R@1"] == top)
    lines += ["", f"R@1 asking the least confident by {policy['signal']} first (ask_curve.png): "
              + ", ".join(f"{q}% {curve[q]:.1f}" for q in (0, 10, 20, 25, 30, 50, 100) if q in curve)
              + f". A perfect asker reaches its best, {top:.1f}, asking {perfect['asked_percent']:.0f}%."]
    return "\n".join(lines) + "\n"
