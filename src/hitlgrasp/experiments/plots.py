"""The experiments' PNG figures: F1 against the intervention rate, and the asking robot's R@1 against the share
of scenes it asks. matplotlib draws off-screen (Agg), so a robot or CI machine without a display can make them."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any


@contextmanager
def figure_to(path: Path) -> Iterator[Any]:
    """Axes of a small figure, saved to ``path`` as PNG when the block ends."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(figsize=(5, 3.5), dpi=120)
    try:
        yield axes
        axes.grid(alpha=0.3)
        axes.legend(fontsize=8)
        figure.tight_layout()
        figure.savefig(path)
    finally:
        plt.close(figure)


def plot_intervention_curve(result: dict, path: Path) -> None:
    """F1@k of SceneText-BERT and SceneText-Interv-BERT at each intervention rate (``intervention-curve``)."""
    rates = [100 * r["rate"] for r in result["rows"]]
    with figure_to(path) as axes:
        for name, marker in (("SceneText-BERT", "o"), ("SceneText-Interv-BERT", "s")):
            axes.plot(rates, [r[name] for r in result["rows"]], marker=marker, label=name)
        axes.set_xlabel("intervention rate (%)")
        axes.set_ylabel(f"F1@{result['k']} (%)")
        axes.set_xticks(rates)


def plot_ask_curve(result: dict, path: Path) -> None:
    """R@1 against the share of scenes asked (``table1``): the committed signal's curve, a perfect asker's, full
    intervention less 1 point (the target) and the asking robot's own point."""
    curves = result["ask_policy_curves"]
    full = result["rows"]["SceneText-Interv-BERT"]["R@1"]
    ask = result["rows"]["SceneText-Ask-BERT"]
    labels = {"committed signal": f"{result['ask_policy']['signal']} (asking the least confident first)",
              "perfect asker": "perfect asker"}
    with figure_to(path) as axes:
        for (name, label), style in zip(labels.items(), ("-", ":")):
            axes.plot([p["asked_percent"] for p in curves[name]], [p["R@1"] for p in curves[name]], style, label=label)
        axes.axhline(full, color="grey", lw=0.8, label=f"SceneText-Interv-BERT {full:.1f}")
        axes.axhline(full - 1, color="grey", lw=0.8, ls="--", label="1 point below it")
        axes.plot([ask["asked_percent"]], [ask["R@1"]], "o", color="black",
                  label=f"SceneText-Ask-BERT: {ask['R@1']:.1f} asking {ask['asked_percent']:.1f}%")
        axes.set_xlabel("scenes asked (%)")
        axes.set_ylabel("R@1 (%)")
        axes.set_xlim(0, 100)
