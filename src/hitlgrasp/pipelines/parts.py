"""The trained parts the pipelines are composed from, each loaded once, from the committed weights by default."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hitlgrasp.paths import (
    DEFAULT_CAPTIONER_WEIGHTS,
    DEFAULT_GRASP_WEIGHTS,
    DEFAULT_GROUNDING_WEIGHTS,
    DEFAULT_SCENE_GRAPH_WEIGHTS,
)

ENCODERS = ("bert", "transformer")


@dataclass
class Parts:
    """Checkpoint stems of every part (committed weights unless given); models load on first use."""

    captioner: Path = DEFAULT_CAPTIONER_WEIGHTS
    grounding: dict[str, Path] = field(default_factory=lambda: dict(DEFAULT_GROUNDING_WEIGHTS))
    kgpn: Path = DEFAULT_GRASP_WEIGHTS["oracle"]
    end2end: Path = DEFAULT_GRASP_WEIGHTS["end2end"]
    scene_graph: Path = DEFAULT_SCENE_GRAPH_WEIGHTS
    # the grounding model may read the region detector's pyramid instead of running its own copy of that encoder
    share_encoder: bool = True
    # a grounding model with a region choice chooses its box among the explainer's regions (region_choice.py)
    grounding_regions: bool = True
    # the grasp detector's test-time flip: None follows each checkpoint's ``eval.flip_test``
    flip_grasps: bool | None = None
    _loaded: dict[str, Any] = field(default_factory=dict, repr=False)

    def _load(self, key: str, stem: Path, task: str) -> Any:
        if key not in self._loaded:
            from hitlgrasp.registry import load

            loaded = load(stem)
            if loaded.spec.name != task:
                raise ValueError(f"{stem} is a {loaded.spec.name} checkpoint, not {task}")
            self._loaded[key] = loaded
        return self._loaded[key]

    def explainer(self) -> Any:
        """The region detector and captioner (:class:`~hitlgrasp.models.captioner.inference.Explainer`)."""
        if "explainer" not in self._loaded:
            from hitlgrasp.models.captioner.inference import Explainer

            self._loaded["explainer"] = Explainer.load(self.captioner)
        return self._loaded["explainer"]

    def grounder(self, encoder: str) -> Any:
        """The grounding model of ``encoder`` as loaded (model and config; the threshold is in its eval)."""
        return self._load(f"grounding-{encoder}", self.grounding[encoder], "grounding")

    def grounding_shares_detector(self, encoder: str) -> bool:
        """Whether the grounding model of ``encoder`` may read the explainer's detector pyramid instead of
        running its own encoder: it holds the detector's encoder weights, frozen, at the same input size."""
        key = f"shares-{encoder}"
        if not self.share_encoder:
            return False
        if key not in self._loaded:
            model, detector = self.grounder(encoder).model, self.explainer().detector
            same_size = (model.config.width, model.config.height) == (detector.config.width, detector.config.height)
            self._loaded[key] = same_size and model.shares_encoder_with(detector.shared_encoder)
        return self._loaded[key]

    def grounding_reads_regions(self, encoder: str) -> bool:
        """Whether the grounding model of ``encoder`` chooses its box among the explainer's regions: it has a
        region choice, made with the explainer's region detector."""
        if not self.grounding_regions:
            return False
        choice = self.grounder(encoder).model.config.region_choice
        return choice is not None and choice.detector_sha256 == self.explainer().captioner.config.detector_sha256

    def _grasp(self, with_k: bool) -> Any:
        return self._load("kgpn" if with_k else "end2end", self.kgpn if with_k else self.end2end, "grasp")

    def grasp_detector(self, with_k: bool) -> Any:
        return self._grasp(with_k).model

    def grasp_flip(self, with_k: bool) -> bool:
        """Whether the grasp detector reads each image with its mirror image (``flip_grasps``, else as its
        checkpoint was evaluated)."""
        if self.flip_grasps is not None:
            return self.flip_grasps
        return bool(self._grasp(with_k).config.eval.flip_test)

    def scene_graph_model(self, stem: Path | None = None) -> Any:
        """The scene graph of ``stem`` (default: the pipelines' own, ``scene_graph``)."""
        stem = self.scene_graph if stem is None else stem
        return self._load(f"scenegraph:{Path(stem).resolve()}", stem, "scenegraph").model
