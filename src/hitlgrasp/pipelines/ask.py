"""When the asking robot asks (no torch here: the command line reads it on start)."""

from __future__ import annotations

from dataclasses import dataclass

# what the asking robot may read as its confidence: the caption's probability, the grounding score, K-GPN's
# best grasp score, their product, how graspable the scene graph finds the object it is about to pick, or
# that graspability times the best grasp score (is the object free, and can K-GPN hold it)
SIGNALS = ("product", "caption", "grounding", "grasp", "graph", "grasp_graph")
GRAPH_SIGNALS = ("graph", "grasp_graph")  # the signals that need the scene graph's check of the plan


@dataclass(frozen=True)
class AskPolicy:
    """When the asking robot asks: its ``signal`` is below ``threshold``."""

    signal: str = "product"
    threshold: float = 0.0

    def __post_init__(self) -> None:
        if self.signal not in SIGNALS:
            raise ValueError(f"the asking signal is one of {SIGNALS}, not {self.signal!r}")
