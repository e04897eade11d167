"""Ground a person's sentence in any image file: what ``hitlgrasp ground`` and the interactive loop call."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from PIL import Image

from hitlgrasp.data.transforms import image_tensor
from hitlgrasp.language.sentences import check_sentence

MAX_IMAGE_BYTES = 50 << 20
MAX_IMAGE_PIXELS = 40_000_000


class ImageError(ValueError):
    """An image file that cannot be used; ``str()`` says why in one line."""


def read_image(path: Path) -> Image.Image:
    """An RGB image read fully from a regular file of sane size; ImageError otherwise."""
    path = Path(path)
    try:
        if not path.is_file():
            raise ImageError(f"{path}: not a readable image file")
        if path.stat().st_size > MAX_IMAGE_BYTES:
            raise ImageError(f"{path}: larger than {MAX_IMAGE_BYTES >> 20} MiB")
        with Image.open(path) as img:
            if img.width * img.height > MAX_IMAGE_PIXELS:
                raise ImageError(f"{path}: {img.width}x{img.height} pixels is more than this tool reads")
            img.load()
            return img.convert("RGB")
    except ImageError:
        raise
    except (OSError, SyntaxError, ValueError, Image.DecompressionBombError) as err:
        raise ImageError(f"{path}: corrupt or unreadable image ({err})") from None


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
