"""Reading an image file safely: a regular file of sane size, a sane pixel count, decoded in full."""

from __future__ import annotations

import io
from pathlib import Path

from PIL import Image, UnidentifiedImageError

from hitlgrasp.files import UnreadableFile, read_limited

MAX_IMAGE_BYTES = 50 << 20
MAX_IMAGE_PIXELS = 40_000_000


class ImageError(ValueError):
    """An image file that cannot be used; ``str()`` says why in one line."""


def read_image(path: Path, mode: str | None = "RGB", formats: tuple[str, ...] | None = None) -> Image.Image:
    """The image read and decoded fully (a truncated JPEG is an error, not a grey band), in ``mode`` (None:
    as stored). The header's size is checked before decoding, so a declared 65535x65535 image costs nothing.
    ``formats`` (PIL names such as "JPEG"): the only formats accepted; None: any."""
    path = Path(path)
    try:
        data = read_limited(path, MAX_IMAGE_BYTES)
    except UnreadableFile as err:
        raise ImageError(f"{path}: {'missing image' if err.missing else err}") from None
    try:
        with Image.open(io.BytesIO(data), formats=list(formats) if formats else None) as img:
            if img.width * img.height > MAX_IMAGE_PIXELS:
                raise ImageError(f"{path}: {img.width}x{img.height} pixels, more than {MAX_IMAGE_PIXELS} are read")
            img.load()
            return img.convert(mode) if mode else img.copy()
    except ImageError:
        raise
    except UnidentifiedImageError:
        expected = f"a {' or '.join(formats)} image" if formats else "an image format that can be read"
        raise ImageError(f"{path}: not {expected}") from None
    except (OSError, SyntaxError, ValueError, EOFError, Image.DecompressionBombError) as err:
        raise ImageError(f"{path}: corrupt or unreadable image ({err})") from None
