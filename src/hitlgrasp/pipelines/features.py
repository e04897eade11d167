"""One image and every part's features of it, computed on first use and shared.

The image encoders (region detector, grounding visual encoder, grasp backbone) run once per image; what a
person's correction changes (the sentence, hence the box k) re-runs only the text encoder, the grounding
head and the grasp heads, so that a re-plan takes milliseconds.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch
from PIL import Image
from torch import Tensor

from hitlgrasp.data.transforms import image_tensor
from hitlgrasp.models.captioner.model import Caption
from hitlgrasp.models.captioner.relation_check import graph_paths, same_detector
from hitlgrasp.models.region_detector.model import Regions
from hitlgrasp.models.scene_graph.inference import GraphNodes, graspable_nodes
from hitlgrasp.pipelines.parts import Parts


class SceneFeatures:
    def __init__(self, image: Image.Image, parts: Parts):
        self.image, self.parts = image, parts
        self._cache: dict[object, Any] = {}

    def memo(self, key: object, make: Callable[[], Any]) -> Any:
        """``make()``, computed once per key for this image (features, and grasps or boxes already asked for)."""
        if key not in self._cache:
            self._cache[key] = make()
        return self._cache[key]

    def regions(self) -> Regions:
        """The region detector's regions, in the detector's input pixels."""
        return self._detected()[0]

    def _detected(self) -> tuple[Regions, dict[int, Tensor]]:
        return self.memo("regions", lambda: self.parts.explainer().regions_and_pyramid(self.image))

    def caption(self) -> Caption:
        """The robot's explanation (the captioner's first choice)."""
        return self.captions()[0]

    def captions(self) -> list[Caption]:
        """Every final beam of the captioner, in the order the robot would say them; a relation check in the
        captioner reads its scene graphs through :meth:`graph_reading`, which the self-check and the asking
        robot read again."""
        def readings(_: int, regions: Regions) -> list[GraphNodes]:
            c = self.parts.explainer().captioner.config
            check = c.relation_check
            for stem in graph_paths(check):
                same_detector(self.parts.scene_graph_model(stem), stem, c.detector_sha256)
            return [self.graph_reading(stem, check.width, check.height) for stem in graph_paths(check)]

        return self.memo("captions", lambda: self.parts.explainer().captions(self.regions(), readings))

    def graph_reading(self, stem: Path, width: int, height: int) -> GraphNodes:
        """The scene graph of ``stem``'s nodes over the regions (read at ``width`` x ``height``, the detector's
        input), boxes in the detector's input pixels: once per image, file and size."""
        stem = Path(stem).resolve()
        return self.memo(("graph-reading", str(stem), width, height), lambda: graspable_nodes(
            self.parts.scene_graph_model(stem), self.regions(), width, height))

    def grounding_features(self, encoder: str) -> dict[int, Tensor]:
        """The grounding model's image features; from the region detector's pyramid when the detector has
        already run on this image and the grounding model reads a frozen copy of its encoder at the same
        input size (one encoder pass for both)."""
        def make() -> dict[int, Tensor]:
            model = self.parts.grounder(encoder).model
            c = model.config
            with torch.no_grad():
                if "regions" in self._cache and self.parts.grounding_shares_detector(encoder):
                    return model.features_from_pyramid(self._detected()[1], c.height, c.width)
                return model.image_features(image_tensor(self.image, c.width, c.height)[None])

        return self.memo(f"grounding-{encoder}", make)

    def grasp_input_size(self, with_k: bool) -> tuple[int, int]:
        c = self.parts.grasp_detector(with_k).config
        return c.height, c.width

    def grasp_features(self, with_k: bool) -> Tensor:
        """The grasp backbone's features of the image, (1, C, H, W); with the detector's test-time flip
        (``Parts.grasp_flip``), of the image and its mirror image, (2, C, H, W), in one pass."""
        def make() -> Tensor:
            model = self.parts.grasp_detector(with_k)
            height, width = self.grasp_input_size(with_k)
            image = image_tensor(self.image, width, height)[None]
            if self.parts.grasp_flip(with_k):
                image = torch.cat([image, image.flip(3)])
            return model.image_features(image)

        return self.memo(f"grasp-{with_k}", make)
