"""K-GPN's share of a correction's re-plan: its heads on a new k from features cached for the image, with
the image's half of the fusion conv cached too (what the pipelines do) and with the whole fusion conv
run again (as before that split), interleaved on the same scenes so that the machine's drift cancels.

    .venv/bin/python benchmarks/kgpn_replan_speed.py --data data/sim [--threads 2] [--limit 60]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import torch
from torchvision.models.detection.image_list import ImageList

from hitlgrasp.data.records import SceneRecords
from hitlgrasp.data.transforms import image_tensor
from hitlgrasp.pipelines.parts import Parts


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--split", default="test")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--limit", type=int, default=60)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    model = Parts().grasp_detector(True)
    c = model.config
    records = SceneRecords(args.data, args.split)
    whole, cached = [], []
    with torch.inference_mode():
        for i in range(min(args.limit, len(records))):
            record = records[i]
            picture = record.load_image()
            image = image_tensor(picture, c.width, c.height)[None]
            sx, sy = c.width / picture.width, c.height / picture.height
            x1, y1, x2, y2 = record.scene.objects[0].box
            k = [torch.tensor([x1 * sx, y1 * sy, x2 * sx, y2 * sy])]
            z = model.c4((image - model.mean) / model.std)
            visual = model.fusion.visual_part(z)
            images = ImageList(image, [(c.height, c.width)])
            for _ in range(2):
                start = time.perf_counter()
                model._ranked(images, model.fusion(z, k, model.c4.stride, (c.width, c.height)), k, None, c.width, 10)
                middle = time.perf_counter()
                model.predict_from_features(visual, (c.height, c.width), k, top=10)
                whole.append(middle - start)
                cached.append(time.perf_counter() - middle)
    print(f"K-GPN on a new k from cached features: the whole fusion conv again {1000 * statistics.median(whole):.1f} "
          f"ms, the image's half cached {1000 * statistics.median(cached):.1f} ms (medians of {len(whole)} "
          f"interleaved pairs, {args.threads} threads)")


if __name__ == "__main__":
    main()
