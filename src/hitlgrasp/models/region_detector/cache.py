"""The region detector's regions of a whole split, detected once and cached on disk.

Detecting is the slow part of reading an image, so the regions of a split are cached, keyed by the
detector's weights, its settings and the images' files: every captioner and scene-graph training run and evaluation on
that split reads them once.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path

import torch
from torch import Tensor

from hitlgrasp.data.records import SceneRecord
from hitlgrasp.models.region_detector.model import RegionDetector, Regions
from hitlgrasp.paths import PROJECT_ROOT

CACHE_VERSION = 2  # 2: with each region's class_scores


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


def settings_key(detector: RegionDetector) -> str:
    """Changes with any of the detector's settings (proposal counts, thresholds, crop weight), which change
    its regions without changing its weights."""
    return hashlib.sha256(detector.config.model_dump_json().encode()).hexdigest()


def images_key(paths: list[Path]) -> str:
    """Changes when any image file is added, removed, rewritten or moved."""
    digest = hashlib.sha256()
    for path in paths:
        stat = path.stat()
        digest.update(f"{path.resolve()}|{stat.st_size}|{stat.st_mtime_ns}\n".encode())
    return digest.hexdigest()


def _pack(regions: list[Regions]) -> dict[str, Tensor]:
    counts = torch.tensor([len(r.boxes) for r in regions], dtype=torch.long)
    packed = {"counts": counts, "boxes": torch.cat([r.boxes for r in regions]).float(),
              "labels": torch.cat([r.labels for r in regions]).long(),
              "scores": torch.cat([r.scores for r in regions]),
              "features": torch.cat([r.features for r in regions]).half()}
    if regions and all(r.class_scores is not None for r in regions):
        packed["class_scores"] = torch.cat([r.class_scores for r in regions]).half()
    return packed


def _unpack(packed: dict[str, Tensor]) -> list[Regions]:
    counts = packed["counts"].tolist()
    parts = [packed[k].split(counts) for k in ("boxes", "labels", "scores", "features")]
    if "class_scores" in packed:
        parts.append([c.float() for c in packed["class_scores"].split(counts)])
    return [Regions(*fields) for fields in zip(*parts)]


def cached_regions(detector: RegionDetector, detector_sha: str, image_paths: list[Path],
                   load_images: Callable[[list[int]], Tensor], batch_size: int = 8,
                   progress: bool = True, variant: str = "") -> list[Regions]:
    """The detector's regions of each image (in the detector's input pixels), from the cache when its key
    matches, else detected now and cached. ``load_images(indices)`` gives a batch of detector inputs;
    ``variant`` names what it does to them beyond reading (such as mirroring), so that it has its own key."""
    from tqdm import tqdm

    key = (f"v{CACHE_VERSION}-{detector_sha[:16]}-{settings_key(detector)[:8]}-{images_key(image_paths)[:24]}"
           f"{'-' + variant if variant else ''}")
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


def detector_path(name: str) -> Path:
    """A checkpoint stem named in a config: absolute, or relative to the project (the committed weights)."""
    path = Path(name)
    return path if path.is_absolute() or path.exists() else PROJECT_ROOT / path


def load_detector(name: str) -> tuple[RegionDetector, str]:
    """The region detector a config names and the sha256 of its weights."""
    from hitlgrasp.engine.checkpoint import paths
    from hitlgrasp.registry import checkpoint_stem, load

    loaded = load(detector_path(name))
    if loaded.spec.name != "detector":
        raise ValueError(f"{name} is a {loaded.spec.name} checkpoint, not a region detector")
    return loaded.model, file_sha256(paths(checkpoint_stem(detector_path(name)))[0])


def split_regions(root: Path, split: str, detector: RegionDetector, detector_sha: str, limit: int | None = None,
                  progress: bool = True, mirrored: bool = False) -> list[tuple[SceneRecord, Regions]]:
    """Every image of the split (the first ``limit``) with its regions, in the detector's input pixels; of
    the mirrored images when ``mirrored`` (for training on flips)."""
    from hitlgrasp.data.detection_dataset import DetectionDataset

    c = detector.config
    data = DetectionDataset(root, split, c.width, c.height, flip=mirrored)
    count = min(limit or len(data.records), len(data.records))
    records = [data.records[i] for i in range(count)]
    offset = len(data.records) if mirrored else 0  # the dataset's mirrored copies follow its plain ones

    def load_images(indices: list[int]) -> Tensor:
        return torch.stack([data[offset + i].image for i in indices])

    found = cached_regions(detector, detector_sha, [r.image_path for r in records], load_images, progress=progress,
                           variant="mirrored" if mirrored else "")
    return list(zip(records, found))


def load_matching_detector(name: str, expected_sha256: str) -> tuple[RegionDetector, str]:
    """:func:`load_detector`, refusing (ValueError) a detector other than the one a model was trained on
    (``expected_sha256``; empty: not trained yet, any detector)."""
    detector, sha = load_detector(name)
    if expected_sha256 and sha != expected_sha256:
        raise ValueError(f"the region detector at {name} is not the one these weights were trained on")
    return detector, sha


def detector_for_training(data: Path, name: str, expected_sha256: str) -> tuple[RegionDetector, str]:
    """For a model trained on the regions: the data root's train and val splits checked (every file read),
    then :func:`load_matching_detector`, its refusal as a ConfigError naming ``model.detector``."""
    from hitlgrasp.config import ConfigError
    from hitlgrasp.data.records import SceneRecords

    for split in ("train", "val"):
        SceneRecords(data, split).check()
    try:
        return load_matching_detector(name, expected_sha256)
    except ValueError as err:
        raise ConfigError(f"model.detector: {err}") from None
