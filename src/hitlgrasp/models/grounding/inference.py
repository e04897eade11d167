"""Ground a person's sentence in any image file: what ``hitlgrasp ground`` and the interactive loop call."""

from __future__ import annotations

from typing import Any

from PIL import Image

from hitlgrasp.data.transforms import image_tensor
from hitlgrasp.language.sentences import check_sentence


def ground_image(model: Any, image: Image.Image, text: str, threshold: float) -> dict[str, Any]:
    """``{"found": True, "box": [x1, y1, x2, y2], "score": s}`` in the image's own pixels, or
    ``{"found": False, "reason": ..., "score": s}``. Raises SentenceError for a sentence it cannot read."""
    text = check_sentence(text)
    config = model.config
    tensor = image_tensor(image, config.width, config.height)
    result = model.ground(tensor[None], [text], threshold=threshold)[0]
    sx, sy = image.width / config.width, image.height / config.height
    x1, y1, x2, y2 = result.box
    if not result.found:
        return {"found": False, "reason": "no object in the image matches the sentence",
                "score": round(result.score, 4)}
    return {"found": True, "box": [round(x1 * sx, 1), round(y1 * sy, 1), round(x2 * sx, 1), round(y2 * sy, 1)],
            "score": round(result.score, 4)}

