"""The pipelines: each takes an image (and, where it has one, a person), says which object it chose and why,
and returns ranked grasps.

- ``End2End``: MultiGrasp over the whole image, no object chosen.
- ``SceneGraph-Rep``: the scene graph's most graspable node is k for K-GPN.
- ``SceneText-Transformer`` / ``SceneText-BERT``: the robot's explanation, grounded, is k. With a self-check
  (pipelines/self_check.py) the robot first asks the scene graph whether that object is graspable and may say
  its next explanation instead.
- ``SceneText-Interv-Oracle``: as SceneText-BERT; where the person intervenes, the true box of a
  collision-free object is k.
- ``SceneText-Interv-Transformer`` / ``-BERT``: where the person intervenes, their sentence, grounded, is k.
- ``SceneText-Ask-BERT``: the robot asks the person only when its confidence in its plan (one of
  :data:`SIGNALS`, chosen on val) is below a threshold.

Boxes are in the image's pixels; grasps in the grasp detector's input pixels (the generated images' own).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import torch

from hitlgrasp.data.transforms import scale_boxes
from hitlgrasp.models.box_geometry import most_overlapping
from hitlgrasp.models.grasp_detector.model import GraspPrediction
from hitlgrasp.models.grounding.inference import grounding_threshold
from hitlgrasp.models.grounding.region_choice import RegionTable
from hitlgrasp.models.scene_graph.inference import GraphNodes, node_figure_at
from hitlgrasp.paths import WEIGHTS
from hitlgrasp.pipelines.ask import COVER_SIGNALS, GRAPH_SIGNALS, AskPolicy
from hitlgrasp.pipelines.features import SceneFeatures
from hitlgrasp.pipelines.parts import Parts
from hitlgrasp.pipelines.self_check import SelfCheck, load_self_check

Box = list[float]
@dataclass(frozen=True)
class Correction:
    """What a person gives back: a sentence to ground, or (the oracle) an object's box in image pixels."""

    text: str | None = None
    box: Box | None = None


# a person reads the robot's explanation and corrects it, or returns None to let it go on
Person = Callable[[str], Correction | None]


@dataclass
class Plan:
    pipeline: str
    grasps: list[GraspPrediction]
    box: Box | None = None  # the k given to K-GPN, image pixels (None: no object chosen)
    explanation: str | None = None  # what the robot said it would pick
    explanation_score: float | None = None
    sentence: str | None = None  # the sentence that was grounded (the robot's or the person's)
    grounding_score: float | None = None
    found: bool = True  # False when the grounded sentence's object was not found (then no k)
    asked: bool = False  # the robot asked the person
    corrected: bool = False  # the person corrected it
    confidence: float | None = None  # the asking robot's confidence in its own plan
    graph_score: float | None = None  # how graspable the scene graph finds the object at k (when asked for)
    covered_score: float | None = None  # how likely the scene graph finds it that something lies on it (same)
    dropped_explanation: str | None = None  # the robot's first explanation, where its self-check said another
    extra: dict = field(default_factory=dict)

    @property
    def top_grasp_score(self) -> float:
        return self.grasps[0].score if self.grasps else 0.0

    def signal(self, name: str) -> float:
        """The plan's confidence as one of :data:`SIGNALS` says it."""
        return signal_value(name, self.explanation_score, self.grounding_score, self.top_grasp_score,
                            self.graph_score, self.covered_score)


class Planner:
    """Every pipeline from one set of parts. ``self_check``: how the robot checks its explanation before it
    speaks (default: the committed ``configs/self_check.json``; ``SelfCheck()`` says the first explanation)."""

    def __init__(self, parts: Parts | None = None, top: int = 10, self_check: SelfCheck | None = None):
        self.parts, self.top = parts or Parts(), top
        self.self_check = load_self_check() if self_check is None else self_check

    def features(self, image) -> SceneFeatures:
        return SceneFeatures(image, self.parts)

    # ---- the parts' steps ------------------------------------------------------------------------------
    def grasps(self, scene: SceneFeatures, box: Box | None, with_k: bool = True) -> list[GraspPrediction]:
        """K-GPN's ranked grasps on ``box`` (End2End's with ``with_k`` False), from the cached backbone map."""
        key = ("grasps", with_k, None if box is None else tuple(round(v, 2) for v in box))
        return scene.memo(key, lambda: self._grasps(scene, box, with_k))

    def _grasps(self, scene: SceneFeatures, box: Box | None, with_k: bool) -> list[GraspPrediction]:
        model = self.parts.grasp_detector(with_k)
        height, width = scene.grasp_input_size(with_k)
        k = None
        if with_k and box is not None:
            k = [pixel_box_at(box, scene, width, height)]
        visual = scene.grasp_features(with_k)
        named = [self.region_class(scene, box)] if k is not None and model.config.class_input else None
        return model.predict_from_features(visual[:1], (height, width), k, top=self.top,
                                           mirrored_visual=visual[1:] if len(visual) > 1 else None,
                                           k_classes=named)[0]

    def region_class(self, scene: SceneFeatures, box: Box, min_iou: float = 0.5) -> int | None:
        """The class the region detector gives the detection that overlaps ``box`` (image pixels) most, if by
        ``min_iou``: what K-GPN's class input is told the grounded object is (None: unknown)."""
        regions = scene.regions()
        c = self.parts.explainer().detector.config
        k = pixel_box_at(box, scene, c.width, c.height)
        best = most_overlapping(regions.boxes.float(), k, min_iou)
        return None if best is None else int(regions.labels[best])

    def ground(self, scene: SceneFeatures, text: str, encoder: str) -> tuple[Box, float, bool]:
        """(box in image pixels, score, found) of a sentence, from the cached visual features."""
        return scene.memo(("ground", encoder, text), lambda: self._ground(scene, text, encoder))

    def _ground(self, scene: SceneFeatures, text: str, encoder: str) -> tuple[Box, float, bool]:
        loaded = self.parts.grounder(encoder)
        model = loaded.model
        table = None
        if self.parts.grounding_reads_regions(encoder):
            c = self.parts.explainer().detector.config
            every_class = model.config.region_choice.every_class
            table = scene.memo(("region-table", encoder), lambda: RegionTable.from_regions(
                scene.regions(), model.config.width / c.width, model.config.height / c.height, every_class))
        threshold = grounding_threshold(loaded.config, table is not None)
        result = model.ground_sentence(scene.grounding_features(encoder), text, threshold, table)
        sx, sy = scene.image.width / model.config.width, scene.image.height / model.config.height
        x1, y1, x2, y2 = result.box
        return [x1 * sx, y1 * sy, x2 * sx, y2 * sy], result.score, result.found

    # ---- pipelines ------------------------------------------------------------------------------------
    def end2end(self, scene: SceneFeatures) -> Plan:
        return Plan("End2End", self.grasps(scene, None, with_k=False))

    def graph_nodes(self, scene: SceneFeatures, stem: Path | None = None) -> GraphNodes:
        """The nodes of the scene graph of ``stem`` (default: the pipelines' own), boxes in image pixels,
        computed once per image and file."""
        stem = Path(self.parts.scene_graph if stem is None else stem).resolve()

        def make() -> GraphNodes:
            c = self.parts.explainer().detector.config
            found = scene.graph_reading(stem, c.width, c.height)
            sx, sy = scene.image.width / c.width, scene.image.height / c.height
            return found._replace(boxes=found.boxes * torch.tensor([sx, sy, sx, sy]))

        return scene.memo(("graph-nodes", str(stem)), make)

    def graph_score(self, scene: SceneFeatures, box: Box | None, stems: Sequence[Path | None] = (None,)) -> float:
        """How graspable the scene graphs of ``stems`` find the object at ``box``, averaged (0 without a box)."""
        return self._node_mean(scene, box, stems, "graspable")

    def covered_score(self, scene: SceneFeatures, box: Box | None, stems: Sequence[Path | None] = (None,)
                      ) -> float:
        """How likely the scene graphs of ``stems`` find it that something lies on the object at ``box``,
        averaged (0 without a box, or where a graph has no node there)."""
        return self._node_mean(scene, box, stems, "covered")

    def _node_mean(self, scene: SceneFeatures, box: Box | None, stems: Sequence[Path | None], figure: str
                   ) -> float:
        if box is None:
            return 0.0
        return sum(node_figure_at(nodes.boxes, getattr(nodes, figure), box)
                   for nodes in (self.graph_nodes(scene, stem) for stem in stems)) / len(stems)

    def asking_graphs(self, policy: AskPolicy) -> tuple[Path | None, ...]:
        """The scene-graph files whose graspability ``policy``'s graph signals average."""
        return graph_stems(policy.graphs)

    def check_with_graphs(self, scene: SceneFeatures, plan: Plan, policy: AskPolicy, every: bool = False) -> None:
        """Fill in the plan's scene-graph figures that ``policy``'s signal reads (``every``: both, as Table 1
        keeps them per scene)."""
        stems = self.asking_graphs(policy)
        if every or policy.signal in GRAPH_SIGNALS:
            plan.graph_score = self.graph_score(scene, plan.box, stems)
        if every or policy.signal in COVER_SIGNALS:
            plan.covered_score = self.covered_score(scene, plan.box, stems)

    def scene_graph(self, scene: SceneFeatures) -> Plan:
        nodes = self.graph_nodes(scene)
        boxes, probs = nodes.boxes, nodes.graspable
        if not len(boxes):
            return Plan("SceneGraph-Rep", self.grasps(scene, None), found=False)
        best = int(probs.argmax())
        box = boxes[best].tolist()
        return Plan("SceneGraph-Rep", self.grasps(scene, box), box=box, grounding_score=float(probs[best]))

    def replan(self, scene: SceneFeatures, text: str, encoder: str = "bert", name: str = "re-plan") -> Plan:
        """Ground ``text`` and grasp its object, reusing every image feature already computed."""
        box, score, found = self.ground(scene, text, encoder)
        return Plan(name, self.grasps(scene, box if found else None), box=box if found else None, sentence=text,
                    grounding_score=score, found=found)

    def scene_text(self, scene: SceneFeatures, encoder: str) -> Plan:
        """The robot explains, grounds its explanation and grasps that object; with the self-check on, it says
        the first of its best explanations whose object the scene graphs find graspable enough, else the one
        whose object they find most graspable."""
        name = f"SceneText-{encoder_name(encoder)}"
        check, captions = self.self_check, scene.captions()
        stems = graph_stems(check.graphs)
        plans: dict[int, Plan] = {}
        graspable: dict[int, float] = {}

        def plan_of(k: int) -> Plan:
            if k not in plans:
                plans[k] = self.replan(scene, captions[k].text, encoder, name)
            return plans[k]

        def graspability(k: int) -> float:
            graspable[k] = self.graph_score(scene, plan_of(k).box, stems)
            return graspable[k]

        said = check.choose(graspability, len(captions)) if check.on else 0
        plan, caption = plan_of(said), captions[said]
        plan.explanation, plan.explanation_score = caption.text, caption.score
        if check.on:
            plan.graph_score = graspable[said]
            if said:
                plan.dropped_explanation = captions[0].text
        plan.confidence = plan.signal("product")
        return plan

    def intervened(self, scene: SceneFeatures, encoder: str, person: Person, oracle: bool = False) -> Plan:
        """The robot explains; the person may correct it (a sentence, or with ``oracle`` a true box)."""
        own = self.scene_text(scene, encoder)
        name = "SceneText-Interv-Oracle" if oracle else f"SceneText-Interv-{encoder_name(encoder)}"
        correction = person(own.explanation or "")
        if correction is None:
            return replace(own, pipeline=name)
        if oracle and correction.box is not None:
            fixed = Plan(name, self.grasps(scene, correction.box), box=correction.box)
        elif correction.text is not None:
            fixed = self.replan(scene, correction.text, encoder, name)
        else:
            return replace(own, pipeline=name)
        fixed.explanation, fixed.explanation_score, fixed.corrected = own.explanation, own.explanation_score, True
        return fixed

    def ask(self, scene: SceneFeatures, person: Person, policy: AskPolicy, encoder: str = "bert") -> Plan:
        """SceneText-Ask: asks the person (who may correct it) only when the policy's signal is below its
        threshold; the plan's ``confidence`` is that signal."""
        own = self.scene_text(scene, encoder)
        name = f"SceneText-Ask-{encoder_name(encoder)}"
        self.check_with_graphs(scene, own, policy)
        confidence = own.signal(policy.signal)
        if confidence >= policy.threshold:
            return replace(own, pipeline=name, confidence=confidence)
        plan = self.intervened(scene, encoder, person)
        return replace(plan, pipeline=name, asked=True, confidence=confidence)


def pixel_box_at(box: Box, scene: SceneFeatures, width: int, height: int) -> torch.Tensor:
    """``box`` (image pixels, whole or not) at a model's input size, as float32: a box of ints scaled as an int
    tensor would truncate."""
    sx, sy = width / scene.image.width, height / scene.image.height
    return scale_boxes(torch.tensor([box], dtype=torch.float32), sx, sy)[0]


def signal_value(name: str, caption: float | None, grounding: float | None, grasp: float | None,
                 graph: float | None, covered: float | None = None) -> float:
    """One of :data:`SIGNALS` from a plan's scores (a missing score counts as 0)."""
    caption, grounding, grasp, graph, covered = (v or 0.0 for v in (caption, grounding, grasp, graph, covered))
    return {"product": caption * grounding * grasp, "caption": caption, "grounding": grounding, "grasp": grasp,
            "graph": graph, "grasp_graph": grasp * graph, "grasp_graph_clear": grasp * graph * (1.0 - covered)}[name]


def graph_stems(names: Sequence[str]) -> tuple[Path | None, ...]:
    """Scene-graph files named in weights/ (or absolute) as checkpoint stems; none named: the pipelines' own."""
    return tuple(WEIGHTS / name for name in names) or (None,)


def encoder_name(encoder: str) -> str:
    return {"bert": "BERT", "transformer": "Transformer"}[encoder]
