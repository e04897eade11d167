"""When the asking robot asks (no torch here: the command line reads it on start)."""

from __future__ import annotations

from dataclasses import dataclass

# what the asking robot may read as its confidence, in words for a person reading why it asked: the caption's
# probability, the grounding score, K-GPN's best grasp score, their product, how graspable the scene graph finds
# the object it is about to pick, that graspability times the best grasp score (is the object free, and can K-GPN
# hold it), or that times the chance that nothing lies on the object by the graph's own edges (a second, more
# direct reading of "free")
SIGNAL_WORDS = {"product": "caption probability x grounding score x grasp score", "caption": "caption probability",
                "grounding": "grounding score", "grasp": "grasp score", "graph": "the scene graphs' graspability",
                "grasp_graph": "grasp score x the scene graphs' graspability",
                "grasp_graph_clear": "grasp score x the scene graphs' graspability x their chance that nothing "
                                     "lies on it"}
SIGNALS = tuple(SIGNAL_WORDS)
GRAPH_SIGNALS = ("graph", "grasp_graph", "grasp_graph_clear")  # the signals that read the graphs' graspability
COVER_SIGNALS = ("grasp_graph_clear",)  # and those that read what lies on the object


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
        object.__setattr__(self, "graphs", graph_names(self.graphs, "the asking robot's"))


def graph_names(graphs: object, whose: str) -> tuple[str, ...]:
    """``graphs`` as a tuple of scene-graph file names, or a ValueError saying ``whose`` they were."""
    if isinstance(graphs, str) or not isinstance(graphs, (list, tuple)) or not all(isinstance(g, str) and g
                                                                                 for g in graphs):
        raise ValueError(f"{whose} scene graphs are a list of file names, not {graphs!r}")
    return tuple(graphs)
