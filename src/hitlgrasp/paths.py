"""Where the committed sample scenes, configs and default weights live.

They sit in the checkout beside ``src/`` (``make demo`` installs the package editable);
``HITLGRASP_HOME`` points elsewhere, for a wheel install next to a copy of those folders.
"""

from __future__ import annotations

import os
from pathlib import Path

PROJECT_ROOT = Path(os.environ.get("HITLGRASP_HOME") or Path(__file__).resolve().parents[2])
SAMPLES = PROJECT_ROOT / "samples"
CONFIGS = PROJECT_ROOT / "configs"
WEIGHTS = PROJECT_ROOT / "weights"

DEFAULT_GRASP_WEIGHTS = {"oracle": WEIGHTS / "grasp_kgpn", "end2end": WEIGHTS / "grasp_end2end"}
DEFAULT_GROUNDING_WEIGHTS = {"bert": WEIGHTS / "grounding_bert", "transformer": WEIGHTS / "grounding_transformer"}
DEFAULT_DETECTOR_WEIGHTS = WEIGHTS / "region_detector"
DEFAULT_CAPTIONER_WEIGHTS = WEIGHTS / "captioner"
DEFAULT_SCENE_GRAPH_WEIGHTS = WEIGHTS / "scene_graph"
