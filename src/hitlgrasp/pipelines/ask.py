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
    # the scene-graph files whose graspability the graph signals average (stems in the weights folder or absolute);
    # empty: the pipelines' own scene graph. A second file trained on other scenes errs on other objects.
    graphs: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.signal not in SIGNALS:
            raise ValueError(f"the asking signal is one of {SIGNALS}, not {self.signal!r}")
        if isinstance(self.graphs, str) or not all(isinstance(g, str) and g for g in self.graphs):
            raise ValueError(f"the asking robot's scene graphs are a list of file names, not {self.graphs!r}")
        object.__setattr__(self, "graphs", tuple(self.graphs))
