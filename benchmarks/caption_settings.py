"""The captioner's accuracy on val for each way of choosing its explanation among its beams.

    .venv/bin/python benchmarks/caption_settings.py --data data/sim [--checkpoint CKPT] [--beams 3,5]
        [--support-weights 0,0.5,1,2] [--every-class] [--split val] [--limit N]

Beam size, ``detected_classes_only``, ``support_weight`` and ``every_class``
(models/captioner/region_check.py) are inference settings: they are chosen here on val, never on test,
and written into the captioner's config. Each beam search runs once per beam size and constraint; the
support weights only re-rank its beams.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch

from hitlgrasp.evaluation.caption_eval import caption_metrics
from hitlgrasp.models.captioner.model import pad_regions
from hitlgrasp.models.captioner.region_check import choose, detected_words, every_reading
from hitlgrasp.models.captioner.samples import caption_samples
from hitlgrasp.models.region_detector.cache import load_matching_detector
from hitlgrasp.registry import load


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--checkpoint", type=Path, default=Path("weights/captioner"))
    parser.add_argument("--beams", default="3,5")
    parser.add_argument("--support-weights", default="0,0.5,1,2")
    parser.add_argument("--split", default="val")
    parser.add_argument("--limit", type=int, default=None)
    parser.add_argument("--every-class", action="store_true", help="read regions as every class they score as")
    args = parser.parse_args()
    torch.set_num_threads(1)
    model = load(args.checkpoint).model.eval()
    c = model.config
    detector, sha = load_matching_detector(c.detector, c.detector_sha256)
    samples = caption_samples(args.data, args.split, detector, sha, c.class_features, args.limit, progress=False)
    detected = [every_reading(s.detected) if args.every_class else s.detected for s in samples]
    weights = [float(w) for w in args.support_weights.split(",")]
    for beam_size in (int(b) for b in args.beams.split(",")):
        for constrained in (False, True):
            beams = []
            with torch.inference_mode():
                for start in range(0, len(samples), 16):
                    batch = samples[start:start + 16]
                    regions, padding = pad_regions([s.regions for s in batch])
                    allowed = (torch.stack([detected_words(c.vocabulary, d, c.region_min_score)
                                            for d in detected[start:start + 16]]) if constrained else None)
                    beams += model.beam_candidates(model.encode(regions, padding), padding, beam_size, allowed)
            for weight in weights:
                texts = [choose(b, d, c.region_min_score, weight).text for b, d in zip(beams, detected)]
                m = caption_metrics((s.record, s.in_scene(t), s.targets) for s, t in zip(samples, texts))
                print(f"beams {beam_size} detected_classes_only {constrained!s:5} support_weight {weight:g}: "
                      f"accuracy {m['accuracy']:.1f} subject_accuracy {m['subject_accuracy']:.1f} "
                      f"CIDEr-D {m['CIDEr-D']:.1f} ({args.split}, {len(samples)} images)", flush=True)


if __name__ == "__main__":
    main()
