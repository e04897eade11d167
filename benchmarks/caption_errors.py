"""What goes wrong in the captioner's explanations: per image, the first reason its sentence fails.

    .venv/bin/python benchmarks/caption_errors.py --data data/sim --predictions FILE.jsonl [--split val]

FILE.jsonl comes from ``hitlgrasp eval captioner --predictions``. Kinds, checked in this order: unreadable
(not "A relation B"), subject or object not on the table (a detector miss or a wrong class), relation
false for every such pair, subject not collision-free (true but the wrong object to pick), right.
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path

from hitlgrasp.data.records import SceneRecords
from hitlgrasp.language.checker import DescriptionError, check_description


def kind(text: str, record) -> str:
    try:
        result = check_description(text, record.scene, record.lvmrd.graph)
    except DescriptionError:
        return "unreadable"
    if not result.subject_on_table:
        return "subject not on the table"
    if not result.object_on_table:
        return "object not on the table"
    if not result.true:
        return f"relation false ({result.parsed.relation})"
    return "right" if result.subject_collision_free else "subject not collision-free"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--predictions", type=Path, required=True)
    parser.add_argument("--split", default="val")
    args = parser.parse_args()
    records = SceneRecords(args.data, args.split)
    counts: Counter[str] = Counter()
    for line in args.predictions.read_text().splitlines():
        row = json.loads(line)
        counts[kind(row["text"], records.record(row["image_id"]))] += 1
    total = sum(counts.values())
    for name, count in counts.most_common():
        print(f"{name:32s} {100 * count / total:5.1f}%")
    print(f"({total} images, {args.split})")


if __name__ == "__main__":
    main()
