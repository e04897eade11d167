"""Turn a VMRD root into an L-VMRD root: copy VMRD files, add LVMRD/*.json and split files."""

from __future__ import annotations

import shutil
from dataclasses import dataclass, field
from pathlib import Path

from tqdm import tqdm

from hitlgrasp.data.lvmrd import build_lvmrd, write_lvmrd
from hitlgrasp.data.splits import make_splits, write_splits
from hitlgrasp.data.validate import check_scene
from hitlgrasp.data.vmrd import DatasetError, Problem, image_path, list_image_ids, read_scene, write_scene


@dataclass
class BuildReport:
    built: list[str] = field(default_factory=list)
    dropped: list[Problem] = field(default_factory=list)
    dropped_ids: list[str] = field(default_factory=list)


def build_lvmrd_root(vmrd_root: Path, out: Path, seed: int = 0, progress: bool = True) -> BuildReport:
    """Scenes with problems are dropped (as the paper drops 7 badly labelled VMRD samples) and reported."""
    vmrd_root, out = Path(vmrd_root), Path(out)
    if vmrd_root.resolve() == out.resolve():
        raise DatasetError([Problem(str(out), "--out", "must differ from the VMRD root, so that its "
                                                       "own split files are kept")])
    report = BuildReport()
    for image_id in tqdm(list_image_ids(vmrd_root), desc="build L-VMRD", disable=not progress):
        try:
            scene = read_scene(vmrd_root, image_id)
        except DatasetError as err:
            report.dropped.extend(err.problems)
            report.dropped_ids.append(image_id)
            continue
        problems = check_scene(vmrd_root, scene)
        if problems:
            report.dropped.extend(problems)
            report.dropped_ids.append(image_id)
            continue
        write_scene(out, scene)
        target = image_path(out, image_id)
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(image_path(vmrd_root, image_id), target)
        write_lvmrd(build_lvmrd(scene, seed), out)
        report.built.append(image_id)
    if report.built:
        write_splits(out, make_splits(report.built, seed))
    return report
