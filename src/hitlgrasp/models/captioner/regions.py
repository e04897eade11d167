"""What the captioner reads of an image: the region detector's regions, as one input vector each.

Each region is its detector feature vector, its box geometry (the paper's box features) and, as an option,
its detected class (one-hot times its score). Detecting is the slow part of explaining an image, so the
regions of a whole split are cached on disk, keyed by the detector's weights and the images' files: every
captioner training run and evaluation on that split reads them once.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path

import torch
from torch import Tensor

from hitlgrasp.models.region_detector.model import RegionDetector, Regions
from hitlgrasp.structures.scene import CLASSES

BOX_FEATURES = 7  # x1, y1, x2, y2, width, height (fractions of the image) and area (of the image)
CACHE_VERSION = 1


def input_size(feature_dim: int, class_features: bool) -> int:
    return feature_dim + BOX_FEATURES + (len(CLASSES) if class_features else 0)


def region_inputs(regions: Regions, width: int, height: int, class_features: bool) -> Tensor:
    """(N, input_size) float tensor: feature, box geometry in [0, 1] of a ``width`` x ``height`` image, class."""
    boxes = regions.boxes.float() / torch.tensor([width, height, width, height], dtype=torch.float32)
    size = (boxes[:, 2:] - boxes[:, :2]).clamp(min=0)
    parts = [regions.features.float(), boxes, size, (size[:, 0] * size[:, 1])[:, None]]
    if class_features:
        onehot = torch.zeros(len(boxes), len(CLASSES))
        onehot[torch.arange(len(boxes)), regions.labels.long()] = regions.scores.float()
        parts.append(onehot)
    return torch.cat(parts, 1)


def file_sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for chunk in iter(lambda: handle.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def cache_dir() -> Path:
    """``$HITLGRASP_CACHE/regions``, or ``~/.cache/hitlgrasp/regions``."""
    base = os.environ.get("HITLGRASP_CACHE") or Path.home() / ".cache" / "hitlgrasp"
    return Path(base) / "regions"


def images_key(paths: list[Path]) -> str:
    """Changes when any image file is added, removed, rewritten or moved."""
    digest = hashlib.sha256()
    for path in paths:
        stat = path.stat()
        digest.update(f"{path.resolve()}|{stat.st_size}|{stat.st_mtime_ns}\n".encode())
    return digest.hexdigest()


def _pack(regions: list[Regions]) -> dict[str, Tensor]:
    counts = torch.tensor([len(r.boxes) for r in regions], dtype=torch.long)
    return {"counts": counts, "boxes": torch.cat([r.boxes for r in regions]).float(),
            "labels": torch.cat([r.labels for r in regions]).long(), "scores": torch.cat([r.scores for r in regions]),
            "features": torch.cat([r.features for r in regions]).half()}


def _unpack(packed: dict[str, Tensor]) -> list[Regions]:
    counts = packed["counts"].tolist()
    parts = [packed[k].split(counts) for k in ("boxes", "labels", "scores", "features")]
    return [Regions(*fields) for fields in zip(*parts)]


def cached_regions(detector: RegionDetector, detector_sha: str, image_paths: list[Path],
                   load_images: Callable[[list[int]], Tensor], batch_size: int = 8,
                   progress: bool = True) -> list[Regions]:
    """The detector's regions of each image (in the detector's input pixels), from the cache when its key
    matches, else detected now and cached. ``load_images(indices)`` gives a batch of detector inputs."""
    from tqdm import tqdm

    key = f"v{CACHE_VERSION}-{detector_sha[:16]}-{images_key(image_paths)[:24]}"
    path = cache_dir() / f"{key}.pt"
    if path.exists():
        try:
            packed = torch.load(path, weights_only=True)
            if len(packed["counts"]) == len(image_paths):
                return _unpack(packed)
        except (OSError, RuntimeError, KeyError, EOFError):
            pass  # a broken cache file is detected again below and replaced
    detector.eval()
    found: list[Regions] = []
    for start in tqdm(range(0, len(image_paths), batch_size), desc="detecting regions", disable=not progress,
                      leave=False):
        found.extend(detector.detect(load_images(list(range(start, min(start + batch_size, len(image_paths)))))))
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = path.with_suffix(f".{os.getpid()}.partial")
        torch.save(_pack(found), partial)
        partial.replace(path)
    except OSError:
        pass  # an unwritable cache only costs the next run the detection again
    return found
