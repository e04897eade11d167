"""``hitlgrasp eval grounding`` with the visual encoder reading the image padded as the region detector pads it.

    .venv/bin/python benchmarks/grounding_padded.py --data data/sim --split val --encoder bert [eval options]

The pipelines hand the grounding model the region detector's feature pyramid (one encoder pass for
both, ``Parts.share_encoder``). The detector pads its input below and right to a multiple of 32
pixels, so those maps differ from the grounding model's own near the bottom edge. This runs the
grounding evaluation as if every image went through that padding, to measure what sharing costs.
"""

from __future__ import annotations

import sys

import torch.nn.functional as F
from torch import Tensor

from hitlgrasp.models.darknet import cut_to_input
from hitlgrasp.models.grounding.model import GroundingModel

DIVISOR = 32  # torchvision's GeneralizedRCNNTransform size_divisible, which the region detector keeps


def padded_visual_features(self: GroundingModel, images: Tensor) -> dict[int, Tensor]:
    """The encoder's maps of the normalised image padded with zeros (as the detector pads), cut back to
    the cells of the unpadded image, as ``features_from_pyramid`` cuts the detector's."""
    height, width = images.shape[-2:]
    normalised = F.pad((images - self.mean) / self.std, (0, (-width) % DIVISOR, 0, (-height) % DIVISOR))
    return cut_to_input(self.visual(normalised), self.strides, height, width)


def main() -> None:
    from hitlgrasp.cli import main as cli

    GroundingModel.visual_features = padded_visual_features  # type: ignore[method-assign]
    sys.argv = ["hitlgrasp", "eval", "grounding", *sys.argv[1:]]
    cli()


if __name__ == "__main__":
    main()
