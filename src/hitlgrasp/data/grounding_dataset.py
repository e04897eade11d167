"""The grounding model's view of scene records: an image, its objects' boxes and sentences about them.

A mirrored image comes with its sentences mirrored too ("left" and "right" swapped). Sentences about
an object that is not in the scene ("absent" queries, subject None) are made from the grammar for
training and validation, so that the model learns to say "not found".
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from pathlib import Path

import torch
from torch.utils.data import Dataset

from hitlgrasp.data.class_maps import check_class_maps, class_map
from hitlgrasp.data.records import SceneRecord, SceneRecords
from hitlgrasp.data.scene_graph import RELATIONS
from hitlgrasp.data.transforms import scene_view
from hitlgrasp.language.grammar import absent_class, human_phrasing, robot_phrasings
from hitlgrasp.language.words import swap_left_right
from hitlgrasp.structures.scene import CLASSES

MIRRORED_RELATION = {"left": "right", "right": "left"}


@dataclass(frozen=True)
class Query:
    """A sentence and the VMRD index of the object it means (None: an object that is not in the scene)."""

    text: str
    subject: int | None
    style: str = "robot"
    # the scene's own descriptions also say the other named object (VMRD index) and the relation
    object: int | None = None
    relation: str | None = None


@dataclass
class GroundingSample:
    image_id: str
    image: torch.Tensor  # (3, H, W) in [0, 1]
    boxes: dict[int, torch.Tensor]  # VMRD index -> (4,) box at the model's input size
    queries: list[Query]  # the scene's own descriptions (mirrored with the image)
    names: dict[int, str]  # VMRD index -> class name
    # training only, from a generated root's Segmentation/: (H, W) class id + 1 per pixel, 0 the table
    class_map: torch.Tensor | None = None
    mirrored: bool = False

    @property
    def classes(self) -> set[str]:
        """The class names present, for making absent sentences."""
        return set(self.names.values())


def absent_query(present: set[str], rng: random.Random, style: str = "robot") -> Query:
    """A grammar sentence whose subject is a class the scene does not hold."""
    subject = absent_class(present, rng)
    obj = rng.choice(sorted(present)) if present and rng.random() < 0.7 else rng.choice(CLASSES)
    relation = rng.choice(RELATIONS)
    if style == "human":
        text = human_phrasing(subject, relation, obj, rng)
    else:
        text = rng.choice(robot_phrasings(subject, relation, obj))
    return Query(text, None, "absent")


def with_absent_queries(sample: GroundingSample, styles: tuple[str, ...] = ("robot", "human")) -> list[Query]:
    """The sample's own queries plus one absent-object sentence per phrasing style, seeded by the image
    id, so that every evaluation of an image grounds the same sentences."""
    rng = random.Random(f"absent-{sample.image_id}")
    return sample.queries + [absent_query(sample.classes, rng, style) for style in styles]


def grounding_sample(record: SceneRecord, width: int, height: int, flip: bool = False,
                     styles: tuple[str, ...] = ("robot", "human"), with_class_map: bool = False) -> GroundingSample:
    view = scene_view(record, width, height, flip)
    boxes = {o.index: view.object_boxes[n] for n, o in enumerate(record.scene.objects)}
    queries = [Query(swap_left_right(d.text) if flip else d.text, d.subject, d.style, d.object,
                     MIRRORED_RELATION.get(d.relation, d.relation) if flip else d.relation)
               for d in record.lvmrd.descriptions if d.style in styles]
    return GroundingSample(record.image_id, view.image, boxes, queries, {o.index: o.name for o in record.scene.objects},
                           class_map(record, width, height, flip) if with_class_map else None, flip)


class GroundingDataset(Dataset):
    """One item per image; ``flip`` adds mirrored copies for training."""

    def __init__(self, root: Path, split: str | None, width: int, height: int, flip: bool = False,
                 styles: tuple[str, ...] = ("robot", "human"), class_maps: bool = False):
        """``class_maps``: also each pixel's class, from a generated root's segmentation (training only)."""
        self.records = SceneRecords(root, split)
        self.width, self.height, self.flip, self.styles, self.class_maps = width, height, flip, styles, class_maps

    def __len__(self) -> int:
        return len(self.records) * (2 if self.flip else 1)

    def check_class_maps(self) -> None:
        """Stop before the first step if a segmentation map is missing or broken (DatasetError)."""
        check_class_maps(self.records, self.width, self.height)

    def __getitem__(self, item: int) -> GroundingSample:
        record = self.records[item % len(self.records)]
        return grounding_sample(record, self.width, self.height, item >= len(self.records), self.styles,
                                self.class_maps)


MAX_QUERY_FILE_BYTES = 50 << 20
MAX_QUERY_TEXT = 1000


def read_query_file(path: Path, records: SceneRecords) -> dict[str, list[Query]]:
    """Queries by image id from JSON lines ``{"image_id": "00012", "text": "...", "subject": 3}`` (``subject``
    the VMRD index meant, or null for an object that is not in the scene). ValueError names the bad line."""
    import json

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: not a regular file")
    if path.stat().st_size > MAX_QUERY_FILE_BYTES:
        raise ValueError(f"{path}: larger than {MAX_QUERY_FILE_BYTES >> 20} MiB")
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"{path}: cannot read ({err})") from None
    known = set(records.ids)
    by_image: dict[str, list[Query]] = {}
    for n, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        where = f"{path}: line {n}"
        try:
            entry = json.loads(line)
        except json.JSONDecodeError as err:
            raise ValueError(f"{where}: not JSON ({err})") from None
        if not isinstance(entry, dict) or not {"image_id", "text", "subject"} <= set(entry):
            raise ValueError(f"{where}: expected an object with image_id, text and subject")
        image_id, text, subject = entry["image_id"], entry["text"], entry["subject"]
        if not isinstance(image_id, str) or image_id not in known:
            raise ValueError(f"{where}: image_id {image_id!r} is not an image of {records.root}")
        if not isinstance(text, str) or not text.strip() or len(text) > MAX_QUERY_TEXT:
            raise ValueError(f"{where}: text must be a non-empty string of at most {MAX_QUERY_TEXT} characters")
        if subject is not None and (isinstance(subject, bool) or not isinstance(subject, int)):
            raise ValueError(f"{where}: subject must be an object index or null")
        if subject is not None and subject not in {o.index for o in records.record(image_id).scene.objects}:
            raise ValueError(f"{where}: image {image_id} has no object with index {subject}")
        by_image.setdefault(image_id, []).append(Query(text, subject, str(entry.get("style", "file"))))
    if not by_image:
        raise ValueError(f"{path}: no queries")
    return by_image
