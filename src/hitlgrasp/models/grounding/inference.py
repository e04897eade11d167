"""Ground a person's sentence in any image file: what ``hitlgrasp ground`` and the interactive loop call."""

from __future__ import annotations

from typing import Any

import torch
from PIL import Image

from hitlgrasp.data.transforms import image_tensor
from hitlgrasp.language.sentences import check_sentence


def grounding_threshold(config: Any, with_regions: bool) -> float:
    """The "not found" threshold chosen on val for a grounding run config: the region choice's when the box
    is chosen among the detector's regions, else the one-stage model's own."""
    choice = config.model.region_choice
    return choice.threshold if with_regions and choice is not None else config.eval.threshold


def region_reader(config: Any, use_regions: bool = True) -> Any:
    """The region detector that a grounding model with a region choice reads (None without one, or when
    ``use_regions`` is False); ValueError when it is not the detector the choice was made with."""
    from hitlgrasp.models.grounding.region_choice import RegionReader

    choice = config.model.region_choice
    return RegionReader.load(choice) if use_regions and choice else None


def ground_image(model: Any, image: Image.Image, text: str, threshold: float, reader: Any = None) -> dict[str, Any]:
    """``{"found": True, "box": [x1, y1, x2, y2], "score": s, "read_as": ...}`` in the image's own pixels, or
    ``{"found": False, "reason": ..., "score": s, "read_as": ...}``; ``read_as`` is the sentence as the model
    read it (typos mended, other names of a class as its name), so a person sees what was understood. With a
    :class:`RegionReader`, the box is chosen among its detector's regions. Raises SentenceError for a sentence
    it cannot read."""
    text = check_sentence(text)
    config = model.config
    tensor = image_tensor(image, config.width, config.height)
    with torch.no_grad():
        table = None if reader is None else reader.table(tensor)
        result = model.ground_sentence(model.image_features(tensor[None]), text, threshold, table)
    read_as = model.sentences_as_read([text])[0]
    sx, sy = image.width / config.width, image.height / config.height
    x1, y1, x2, y2 = result.box
    if not result.found:
        return {"found": False, "reason": "no object in the image matches the sentence",
                "score": round(result.score, 4), "read_as": read_as}
    return {"found": True, "box": [round(x1 * sx, 1), round(y1 * sy, 1), round(x2 * sx, 1), round(y2 * sy, 1)],
            "score": round(result.score, 4), "read_as": read_as}
