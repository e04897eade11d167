"""One scene through SceneText-BERT (explain, ground, grasp, and the robot's self-check of its explanation with
the scene graph; target 100 ms), the asking robot's check of its plan with the scene graph after it (the "graph"
signal: nothing more to compute when the self-check read the same files), and a person's correction re-planned
from the cached image features (ground the new sentence, grasp its box; target 30 ms).

    .venv/bin/python benchmarks/pipeline_speed.py --data data/sim [--threads 2] [--own-grounding-encoder]
        [--own-grounding-box] [--no-grasp-flip] [--full-precision-bert] [--full-precision-captioner]
        [--one-thread-roi-align] [--every-thread] [--no-self-check] [--stages] [--paired-threads]

By default the grounding model reads the region detector's pyramid, as the pipelines do; with
--own-grounding-encoder it runs its own copy of that encoder; with --no-grasp-flip K-GPN reads the image
alone, not also its mirror image (its checkpoint's test-time flip, which the pipelines follow); with
--full-precision-bert BERT multiplies by its own single-precision matrices, not half-precision copies, and
with --full-precision-captioner the captioner's beam search does; with --one-thread-roi-align RoIAlign pools
its boxes in torchvision's one call, not spread over the threads (models/threaded_roi_align.py); with
--every-thread the small steps (beam search, grounding a sentence, the scene graphs) run on every thread, not
on one (models/few_threads.py). With
--stages each scene runs a second time, step by step, to say where the time goes (the steps are the ones
``Planner.scene_text`` and ``Planner.replan`` take, in their order). With --paired-threads every scene and
re-plan runs twice in a row, its small steps on one thread and on every thread, the order alternating, and the
figure is the median of the pairs' differences: the machine's speed drifts more from run to run than that.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch

from hitlgrasp.commands.experiment import default_ask_policy
from hitlgrasp.data.records import SceneRecords
from hitlgrasp.models import threaded_roi_align
from hitlgrasp.models.few_threads import use_few_threads
from hitlgrasp.pipelines.features import SceneFeatures
from hitlgrasp.pipelines.parts import Parts
from hitlgrasp.pipelines.planner import Planner
from hitlgrasp.pipelines.self_check import SelfCheck
from hitlgrasp.pipelines.simulated_human import SimulatedHuman

from cpu_steal import StealMeter


def median_ms(times: list[float]) -> str:
    return f"{1000 * statistics.median(times):.1f}"


def timed_stages(planner: Planner, scene: SceneFeatures, text: str | None) -> dict[str, float]:
    """Seconds per step of one scene through SceneText-BERT on a fresh ``scene``, and of the re-plan of
    ``text`` after it (a new sentence each time: its text encoding counts)."""
    model = planner.parts.grounder("bert").model
    steps: dict[str, float] = {}

    def step(name: str, work: Callable[[], Any]) -> Any:
        start = time.perf_counter()
        out = work()
        steps[name] = time.perf_counter() - start
        return out

    model.clear_text_cache()
    step("detector", scene.regions)
    caption = step("captioner", scene.caption)
    step("text encoder", lambda: model.sentence_vectors([caption.text]))  # fills the word cache too
    box, _, found = step("grounding rest", lambda: planner.ground(scene, caption.text, "bert"))
    step("grasp backbone", lambda: scene.grasp_features(True))
    step("K-GPN heads", lambda: planner.grasps(scene, box if found else None))
    if planner.self_check.on:  # the steps above are cached: what is left is the graphs and any next explanation
        step("self-check", lambda: planner.scene_text(scene, "bert"))
    if text is not None:
        model.clear_text_cache()
        step("re-plan: text encoder", lambda: model.sentence_vectors([text]))
        box, _, found = step("re-plan: grounding rest", lambda: planner.ground(scene, text, "bert"))
        step("re-plan: K-GPN heads", lambda: planner.grasps(scene, box if found else None))
    return steps


def timed_scene(planner: Planner, image, text: str | None) -> tuple[float, float | None]:
    """Seconds for one scene through SceneText-BERT on fresh features, and for the re-plan of ``text`` after it."""
    planner.parts.grounder("bert").model.clear_text_cache()
    start = time.perf_counter()
    scene = planner.features(image)
    planner.scene_text(scene, "bert")
    middle = time.perf_counter()
    if text is None:
        return middle - start, None
    planner.replan(scene, text, "bert")
    return middle - start, time.perf_counter() - middle


def paired_threads(planner: Planner, records: SceneRecords, limit: int) -> None:
    """Each scene (and its re-plan) twice in a row, the small steps on one thread and on every thread, the order
    alternating; prints both medians and the median of the pairs' differences."""
    times: dict[bool, list[tuple[float, float | None]]] = {True: [], False: []}
    for i in range(min(limit, len(records))):
        record = records[i]
        image = record.load_image()
        correction = SimulatedHuman(record).correction()
        text = None if correction is None else correction.text
        for few in ((True, False) if i % 2 else (False, True)):
            use_few_threads(few)
            times[few].append(timed_scene(planner, image, text))
    use_few_threads(True)
    for name, column in (("a scene", 0), ("a re-plan", 1)):
        pairs = [(a[column], b[column]) for a, b in zip(times[True][1:], times[False][1:]) if a[column] is not None]
        few, every = ([pair[k] for pair in pairs] for k in (0, 1))
        print(f"{name}: median {median_ms(few)} ms with the small steps on one thread, {median_ms(every)} ms on "
              f"every thread; saved (median of {len(pairs)} pairs) {median_ms([b - a for a, b in pairs])} ms")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--split", default="test")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--limit", type=int, default=100)
    parser.add_argument("--own-grounding-encoder", action="store_true")
    parser.add_argument("--own-grounding-box", action="store_true",
                        help="the grounding model's own box, not chosen among the detector's regions")
    parser.add_argument("--no-grasp-flip", action="store_true", help="K-GPN without its test-time flip")
    parser.add_argument("--full-precision-bert", action="store_true", help="BERT without half-precision weights")
    parser.add_argument("--full-precision-captioner", action="store_true",
                        help="beam search without half-precision weights")
    parser.add_argument("--one-thread-roi-align", action="store_true", help="RoIAlign in one call")
    parser.add_argument("--every-thread", action="store_true",
                        help="the small steps on every thread, not on one")
    parser.add_argument("--no-self-check", action="store_true",
                        help="the robot says its first explanation, without the scene graph's check")
    parser.add_argument("--stages", action="store_true", help="also time each step of the scene and re-plan")
    parser.add_argument("--paired-threads", action="store_true",
                        help="time each scene with the small steps on one thread and on every thread, in turn")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    planner = Planner(Parts(share_encoder=not args.own_grounding_encoder, grounding_regions=not args.own_grounding_box,
                            flip_grasps=False if args.no_grasp_flip else None),
                      self_check=SelfCheck() if args.no_self_check else None)
    records = SceneRecords(args.data, args.split)
    grounding_model = planner.parts.grounder("bert").model
    if args.full_precision_bert:
        grounding_model.text_encoder.use_half_weights(False)
    if args.full_precision_captioner:
        planner.parts.explainer().captioner.use_half_weights(False)
    threaded_roi_align.use_threads(not args.one_thread_roi_align)
    use_few_threads(not args.every_thread)
    if args.paired_threads:
        paired_threads(planner, records, args.limit)
        return
    graphs = planner.asking_graphs(default_ask_policy())  # the asking robot's scene graphs, as committed
    scene_times, graph_times, replan_times = [], [], []
    stages: dict[str, list[float]] = defaultdict(list)
    with StealMeter() as steal:
        for i in range(min(args.limit, len(records))):
            record = records[i]
            image = record.load_image()
            scene_times.append(timed_scene(planner, image, None)[0])
            scene = planner.features(image)
            own = planner.scene_text(scene, "bert")
            start = time.perf_counter()
            planner.graph_score(scene, own.box, graphs)
            graph_times.append(time.perf_counter() - start)
            correction = SimulatedHuman(record).correction()
            text = None if correction is None else correction.text
            if args.stages and i > 0:  # the first scene warms up
                for name, seconds in timed_stages(planner, planner.features(image), text).items():
                    stages[name].append(seconds)
            if text is None:
                continue
            grounding_model.clear_text_cache()  # a new sentence: its text encoding counts
            start = time.perf_counter()
            planner.replan(scene, text, "bert")
            replan_times.append(time.perf_counter() - start)
    scene_times, graph_times, replan_times = scene_times[1:], graph_times[1:], replan_times[1:]  # warm-up calls
    checked = "its self-check included" if planner.self_check.on else "no self-check"
    print(f"SceneText-BERT ({checked}): median {median_ms(scene_times)} ms per scene (p90 "
          f"{1000 * sorted(scene_times)[int(0.9 * (len(scene_times) - 1))]:.1f}); the asking robot's scene-graph "
          f"check after it: median {median_ms(graph_times)} ms; a correction's re-plan from cached features: median "
          f"{median_ms(replan_times)} ms; {len(scene_times)} scenes, {args.threads} threads, {steal.describe()}")
    if stages:
        print("step medians (ms): " + ", ".join(f"{name} {median_ms(times)}" for name, times in stages.items()))


if __name__ == "__main__":
    main()
