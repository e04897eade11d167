"""Explain any image: detect its regions once, then say in words which object the robot will pick.

:class:`Explainer` keeps the detector and the captioner together; :meth:`Explainer.regions` is the expensive
part and its result can be kept and shared (the scene-graph baseline and re-planning read the same regions).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from PIL import Image
from torch import Tensor

from hitlgrasp.data.transforms import image_tensor
from hitlgrasp.models.captioner.model import Caption, Captioner
from hitlgrasp.models.captioner.region_check import GraphReadings, ranked_explanations
from hitlgrasp.models.few_threads import few_threads
from hitlgrasp.models.region_detector.cache import load_matching_detector
from hitlgrasp.models.region_detector.inputs import region_inputs
from hitlgrasp.models.region_detector.model import RegionDetector, Regions


@dataclass
class Explanation:
    text: str
    score: float  # the sentence's probability under the captioner
    log_probability: float
    regions: Regions  # in the image's own pixels

    def to_json(self) -> dict[str, Any]:
        return {"text": self.text, "score": round(self.score, 4), "log_probability": round(self.log_probability, 4)}


class Explainer:
    def __init__(self, detector: RegionDetector, captioner: Captioner):
        self.detector, self.captioner = detector.eval(), captioner.eval()

    @classmethod
    def load(cls, checkpoint: Path) -> Explainer:
        """A captioner checkpoint and the region detector it was trained on; ValueError when they disagree."""
        from hitlgrasp.registry import load

        loaded = load(checkpoint)
        if loaded.spec.name != "captioner":
            raise ValueError(f"{checkpoint} is a {loaded.spec.name} checkpoint, not a captioner")
        m = loaded.model.config
        return cls(load_matching_detector(m.detector, m.detector_sha256)[0], loaded.model)

    @torch.inference_mode()
    def regions(self, image: Image.Image) -> Regions:
        """The detector's regions in the detector's input pixels."""
        return self.regions_and_pyramid(image)[0]

    @torch.inference_mode()
    def regions_and_pyramid(self, image: Image.Image) -> tuple[Regions, dict[int, Tensor]]:
        """The regions and the detector's encoder pyramid of the image at the detector's input size (padded
        as the detector pads it), for a model that can share that pass."""
        c = self.detector.config
        regions, pyramid = self.detector.detect_with_pyramid(image_tensor(image, c.width, c.height)[None])
        return regions[0], pyramid

    @torch.inference_mode()
    def caption(self, regions: Regions) -> Caption:
        return self.captions(regions)[0]

    @torch.inference_mode()
    def captions(self, regions: Regions, graph_readings: GraphReadings | None = None) -> list[Caption]:
        """Every final beam, in the order the robot would say them (:meth:`caption` first); ``graph_readings``:
        where the caller keeps the relation check's graphs' readings of these regions (region_check.py)."""
        c = self.detector.config
        m = self.captioner.config
        with few_threads():  # one image's beam search: small products, faster on one thread
            return ranked_explanations(self.captioner, [region_inputs(regions, c.width, c.height,
                                                                      m.class_features)], [regions],
                                       graph_readings)[0]

    def explain(self, image: Image.Image) -> Explanation:
        regions = self.regions(image)
        caption = self.caption(regions)
        c = self.detector.config
        scale = torch.tensor([image.width / c.width, image.height / c.height] * 2)
        shown = Regions(regions.boxes * scale, regions.labels, regions.scores, regions.features, regions.class_scores)
        return Explanation(caption.text, caption.score, caption.log_probability, shown)
