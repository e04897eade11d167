"""Scenes per second of `hitlgrasp data generate` with 1 and 2 workers at the default size.

    .venv/bin/python benchmarks/generation_speed.py [--scenes 60]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from hitlgrasp.data.synth.generate import GenerateOptions, generate

from cpu_steal import StealMeter

L_VMRD_SIZE = 4676


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--scenes", type=int, default=60)
    args = parser.parse_args()
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as tmp, StealMeter() as steal:
            start = time.perf_counter()
            generate(GenerateOptions(Path(tmp), args.scenes, seed=123), workers=workers, progress=False)
            elapsed = time.perf_counter() - start
        rate = args.scenes / elapsed
        print(f"workers={workers}: {rate:.2f} scenes/s; {L_VMRD_SIZE} scenes would take "
              f"{L_VMRD_SIZE / rate / 60:.1f} min ({steal.describe()})")


if __name__ == "__main__":
    main()
