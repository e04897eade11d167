"""One reader of an L-VMRD root into scene records, for every model.

A record is what one image's files say together: the VMRD scene (objects, boxes,
relationship tree, grasps) and its L-VMRD extension (scene graph, collision-free objects,
surface labels, descriptions). Per-task views (``data/transforms.py``, the datasets)
are built on records and never read the files themselves.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from PIL import Image

from hitlgrasp.config import ConfigError
from hitlgrasp.data.lvmrd import Description, LvmrdAnnotation, lvmrd_path, read_lvmrd
from hitlgrasp.data.vmrd import image_path, list_image_ids, read_scene
from hitlgrasp.structures.scene import Scene


@dataclass(frozen=True)
class SceneRecord:
    root: Path
    scene: Scene
    lvmrd: LvmrdAnnotation

    @property
    def image_id(self) -> str:
        return self.scene.image_id

    @property
    def image_path(self) -> Path:
        return image_path(self.root, self.image_id)

    def load_image(self) -> Image.Image:
        """The image as RGB, read fully now (the file is closed on return)."""
        with Image.open(self.image_path) as img:
            return img.convert("RGB")

    def is_collision_free(self, object_index: int) -> bool:
        return object_index in self.lvmrd.collision_free

    def free_objects_with_grasps(self) -> list[int]:
        """Indices of the objects that can be picked now and have at least one labelled grasp, in scene order:
        the targets that grasp training and grasp evaluation may ask for."""
        with_grasps = {label.object_index for label in self.scene.grasps}
        return [o.index for o in self.scene.objects if o.index in with_grasps and self.is_collision_free(o.index)]

    def descriptions(self, style: str | None = None) -> list[Description]:
        """Every description, or those of one phrasing style ("robot" or "human")."""
        return [d for d in self.lvmrd.descriptions if style is None or d.style == style]


def read_record(root: Path, image_id: str) -> SceneRecord:
    """Raises DatasetError (an unreadable annotation) or OSError / ValueError (an unreadable L-VMRD file)."""
    return SceneRecord(Path(root), read_scene(root, image_id), read_lvmrd(root, image_id))


class SceneRecords(Sequence[SceneRecord]):
    """The records of one split (or every image when ``split`` is None or "all"), read on first use."""

    def __init__(self, root: Path, split: str | None = None):
        self.root = Path(root)
        self.ids = list_image_ids(self.root, split)
        self._cache: dict[str, SceneRecord] = {}

    def __len__(self) -> int:
        return len(self.ids)

    def __getitem__(self, item):  # type: ignore[override]
        if isinstance(item, slice):
            return [self[i] for i in range(*item.indices(len(self)))]
        return self.record(self.ids[item])

    def check(self, images: bool = True) -> None:
        """Read every record (and decode every image) now, so that a broken file stops a command before its
        first step instead of in the middle; DatasetError lists every problem found."""
        from hitlgrasp.data.images import ImageError, read_image
        from hitlgrasp.data.vmrd import DatasetError, Problem

        problems: list[Problem] = []
        for image_id in self.ids:
            try:
                record = self.record(image_id)
                if images:
                    read_image(record.image_path)
            except DatasetError as err:
                problems.extend(err.problems)
            except ImageError as err:
                problems.append(Problem(str(image_path(self.root, image_id)), "image", str(err).split(": ", 1)[-1]))
            except ValueError as err:  # an unreadable or malformed L-VMRD file
                problems.append(Problem(str(lvmrd_path(self.root, image_id)), "json", str(err)))
        if problems:
            raise DatasetError(problems)

    def record(self, image_id: str) -> SceneRecord:
        if image_id not in self._cache:
            self._cache[image_id] = read_record(self.root, image_id)
        return self._cache[image_id]


def checked_split(dataset_class: type, root: Path, split: str | None, width: int, height: int, **options: Any
                  ) -> Any:
    """One split of a root (``None``: every image), every file read and decoded now, so that a broken file
    stops training before its first step (the segmentation maps too when ``class_maps`` is asked for)."""
    dataset = dataset_class(root, split, width, height, **options)
    dataset.records.check()
    if options.get("class_maps"):
        dataset.check_class_maps()
    return dataset


def extra_root_paths(roots: Sequence[str], trained_root: Path) -> list[Path]:
    """``train.extra_roots`` as paths; ConfigError for one that is not a directory or is the root trained on
    itself (its val and test images must stay unseen)."""
    paths = []
    for root in map(Path, roots):
        if not root.is_dir():
            raise ConfigError(f"train.extra_roots: {root} is not a directory")
        if root.resolve() == trained_root.resolve():
            raise ConfigError(f"train.extra_roots: {root} is the root trained on; its val and test images "
                             "must stay unseen")
        paths.append(root)
    return paths


def checked_extra_roots(dataset_class: type, roots: Sequence[str], trained_root: Path, width: int, height: int,
                        **options: Any) -> list[Any]:
    """Every image of each extra root (:func:`extra_root_paths`), with its mirror, each checked as
    ``checked_split`` does."""
    return [checked_split(dataset_class, root, None, width, height, flip=True, **options)
            for root in extra_root_paths(roots, trained_root)]


def checked_train_and_val(dataset_class: type, root: Path, width: int, height: int, **train_options: Any
                          ) -> tuple[Any, Any]:
    """A model family's train split (with mirrored copies and ``train_options``) and val split, both checked
    as ``checked_split`` does."""
    return (checked_split(dataset_class, root, "train", width, height, flip=True, **train_options),
            checked_split(dataset_class, root, "val", width, height))
