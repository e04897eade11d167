"""Train/val/test split files in the paper's 3,740 / 468 / 468 proportions."""

from __future__ import annotations

import random
from pathlib import Path

from hitlgrasp.data.vmrd import IMAGE_SETS

PAPER_SPLIT = {"train": 3740, "val": 468, "test": 468}


def split_sizes(total: int) -> dict[str, int]:
    """Sizes for ``total`` images, proportional to the paper's split (4,676 gives it exactly)."""
    paper_total = sum(PAPER_SPLIT.values())
    val = round(total * PAPER_SPLIT["val"] / paper_total)
    test = round(total * PAPER_SPLIT["test"] / paper_total)
    if total >= 3:
        val, test = max(val, 1), max(test, 1)
    return {"train": total - val - test, "val": val, "test": test}


def make_splits(image_ids: list[str], seed: int) -> dict[str, list[str]]:
    """A seeded shuffle cut into train/val/test; each list sorted."""
    ids = sorted(image_ids)
    random.Random(seed).shuffle(ids)
    sizes = split_sizes(len(ids))
    train_end = sizes["train"]
    val_end = train_end + sizes["val"]
    return {
        "train": sorted(ids[:train_end]),
        "val": sorted(ids[train_end:val_end]),
        "test": sorted(ids[val_end:]),
    }


def write_splits(root: Path, splits: dict[str, list[str]]) -> None:
    """train/val/test files, plus VMRD's own trainval."""
    folder = Path(root) / IMAGE_SETS
    folder.mkdir(parents=True, exist_ok=True)
    files = dict(splits, trainval=sorted(splits["train"] + splits["val"]))
    for name, ids in files.items():
        (folder / f"{name}.txt").write_text("".join(f"{i}\n" for i in ids))
