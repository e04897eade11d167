"""How much of a sentence's subject a frozen BERT sentence vector keeps: a probe (linear, and one hidden
layer) trained to name the subject's class from the vector of training sentences, scored on val's.

    .venv/bin/python benchmarks/text_subject_probe.py --data data/sim [--pooling mean|cls] [--bert DIR]

Near 100% means the text side hands the grounding head the subject; what is missing from 100% is an
upper bound on the grounding accuracy that the frozen encoder allows.
"""

from __future__ import annotations

import argparse
import random
from pathlib import Path

import torch
import torch.nn.functional as F
from torch import nn

from hitlgrasp.data.records import SceneRecords
from hitlgrasp.language.text_encoders import BertSentenceEncoder
from hitlgrasp.structures.scene import CLASSES


def sentences(root: Path, split: str, count: int, rng: random.Random) -> list[tuple[str, int]]:
    found = []
    for record in SceneRecords(root, split):
        names = {o.index: o.name for o in record.scene.objects}
        found += [(d.text, CLASSES.index(names[d.subject])) for d in record.lvmrd.descriptions]
    rng.shuffle(found)
    return found[:count]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--pooling", default="mean", choices=["mean", "cls"])
    parser.add_argument("--bert", help="a local Hugging Face BERT folder (default: the packaged MiniLM)")
    parser.add_argument("--train-sentences", type=int, default=6000)
    parser.add_argument("--val-sentences", type=int, default=2000)
    args = parser.parse_args()
    rng = random.Random(0)
    encoder = BertSentenceEncoder(args.bert, args.pooling).eval()

    def vectors(items: list[tuple[str, int]]) -> tuple[torch.Tensor, torch.Tensor]:
        texts = [t for t, _ in items]
        with torch.no_grad():
            x = torch.cat([encoder(texts[i:i + 256]) for i in range(0, len(texts), 256)])
        return x, torch.tensor([c for _, c in items])

    x_train, y_train = vectors(sentences(args.data, "train", args.train_sentences, rng))
    x_val, y_val = vectors(sentences(args.data, "val", args.val_sentences, rng))
    for hidden in (0, 256):
        torch.manual_seed(0)
        probe = (nn.Linear(encoder.out_dim, len(CLASSES)) if not hidden else
                 nn.Sequential(nn.Linear(encoder.out_dim, hidden), nn.ReLU(), nn.Linear(hidden, len(CLASSES))))
        optimizer = torch.optim.Adam(probe.parameters(), 3e-3)
        for _ in range(1500):
            rows = torch.randint(len(x_train), (256,))
            loss = F.cross_entropy(probe(x_train[rows]), y_train[rows])
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
        with torch.no_grad():
            accuracy = (probe(x_val).argmax(1) == y_val).float().mean().item()
        print(f"{'linear' if not hidden else f'{hidden} hidden'} probe: val subject class {100 * accuracy:.1f}%")


if __name__ == "__main__":
    main()
