"""The robot's check of its own explanation before it speaks (beyond the paper; no torch here).

The captioner's beam ranker picks the explanation likeliest right, but in most scenes where the robot's plan
fails and a person's correction would save it, that explanation names an object with something on top of it
(docs/table1.md). The scene graph rates each region's graspability from all the regions together, a view the
ranker does not have. So the robot grounds its first explanation and asks the scene graphs how graspable that
object is; below ``threshold`` it grounds its next explanation too, and says the first of its ``beams`` best whose
object is graspable enough, else the one whose object is most graspable. The setting is chosen on val and fresh
scenes (``configs/self_check.json``); without that file the robot says its first explanation, as the paper's does.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from hitlgrasp.paths import CONFIGS
from hitlgrasp.pipelines.ask import graph_names
from hitlgrasp.pipelines.setting_files import read_setting

SELF_CHECK_CONFIG = CONFIGS / "self_check.json"


class SelfCheckConfigError(ValueError):
    """``configs/self_check.json`` is there but is not a self-check."""


@dataclass(frozen=True)
class SelfCheck:
    """How many of its best explanations the robot weighs (1: it says its first, no check), the graspability at
    which it says one, and the scene-graph files that rate it (stems in weights/ or absolute; empty: the
    pipelines' own scene graph)."""

    beams: int = 1
    threshold: float = 0.0
    graphs: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.beams, int) or isinstance(self.beams, bool) or self.beams < 1:
            raise ValueError(f"the self-check weighs a whole number of explanations, at least 1, not {self.beams!r}")
        if not 0.0 <= self.threshold <= 1.0:
            raise ValueError(f"the self-check's threshold is a graspability from 0 to 1, not {self.threshold!r}")
        object.__setattr__(self, "graphs", graph_names(self.graphs, "the self-check's"))

    @property
    def on(self) -> bool:
        return self.beams > 1

    def choose(self, graspability: Callable[[int], float], count: int) -> int:
        """Which of ``count`` explanations (best first) the robot says: the first of its ``beams`` best whose object
        is graspable enough, else the most graspable (the first of equals). ``graspability(k)`` rates the k-th;
        it is asked only as far as needed, since each answer costs a grounding and a grasp."""
        best, best_value = 0, float("-inf")
        for k in range(min(self.beams, count)):
            value = graspability(k)
            if value >= self.threshold:
                return k
            if value > best_value:
                best, best_value = k, value
        return best


def load_self_check(path: Path | None = None) -> SelfCheck:
    """The self-check a file holds (default: the committed one); no check without the file. A file that is there
    but malformed is an error naming it, not a robot that silently stops checking itself."""
    def make(setting: dict) -> SelfCheck:
        return SelfCheck(setting["beams"], float(setting["threshold"]), setting.get("graphs", ()))

    return read_setting(SELF_CHECK_CONFIG if path is None else path, make, SelfCheck(), "a self-check",
                        SelfCheckConfigError)
