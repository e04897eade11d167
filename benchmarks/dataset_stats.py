"""Statistics of a generated (or real) L-VMRD root: what the generator's note reports.

    .venv/bin/python benchmarks/dataset_stats.py DIR [--first N]

Each generated scene depends only on the seed, the domain and its index, so
``--first 1000`` of a 4,676-scene set describes exactly a 1,000-scene run of
the same seed.
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

from hitlgrasp.data.lvmrd import read_lvmrd
from hitlgrasp.data.vmrd import list_image_ids, read_scene


def histogram(counter: Counter) -> str:
    return ", ".join(f"{k}: {v}" for k, v in sorted(counter.items()))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("root", type=Path)
    parser.add_argument("--first", type=int, help="only the first N scenes (by id)")
    args = parser.parse_args()
    classes, per_scene, depth, grasps_per_object, descriptions = Counter(), Counter(), Counter(), Counter(), []
    objects = free = repeated = 0
    ids = sorted(list_image_ids(args.root))[:args.first]
    for image_id in ids:
        scene = read_scene(args.root, image_id)
        lvmrd = read_lvmrd(args.root, image_id)
        names = [o.name for o in scene.objects]
        classes.update(names)
        repeated += len(set(names)) < len(names)
        per_scene[len(scene.objects)] += 1
        depth[max((lvmrd.graph.stack_depth(o.index) for o in scene.objects), default=0)] += 1
        for obj in scene.objects:
            grasps_per_object[len(scene.grasps_of(obj.index))] += 1
        objects += len(scene.objects)
        free += len(lvmrd.collision_free)
        descriptions.append(sum(d.style == "robot" for d in lvmrd.descriptions))
    n = len(ids)
    print(f"scenes: {n}, objects: {objects} ({objects / n:.2f} per scene)")
    print(f"objects per scene: {histogram(per_scene)}")
    print(f"tallest stack per scene (1 = no stack): {histogram(depth)}")
    stacked = sum(v for k, v in depth.items() if k >= 2)
    print(f"scenes with a stack of 2+: {100 * stacked / n:.1f}%, of 3+: "
          f"{100 * sum(v for k, v in depth.items() if k >= 3) / n:.1f}%")
    print(f"scenes with a repeated class: {100 * repeated / n:.1f}%")
    total_grasps = sum(k * v for k, v in grasps_per_object.items())
    print(f"grasps per object: mean {total_grasps / objects:.2f}; histogram {histogram(grasps_per_object)}")
    print(f"collision-free objects: {100 * free / objects:.1f}%")
    print(f"robot descriptions per scene: mean {sum(descriptions) / n:.1f}, min {min(descriptions)}, "
          f"max {max(descriptions)}")
    print(f"class frequencies: {histogram(classes)}")


if __name__ == "__main__":
    main()
