"""Where the committed sample scenes, configs and default weights live (an editable install's checkout)."""

from __future__ import annotations

from pathlib import Path

PROJECT_ROOT = Path(__file__).resolve().parents[2]
SAMPLES = PROJECT_ROOT / "samples"
CONFIGS = PROJECT_ROOT / "configs"
WEIGHTS = PROJECT_ROOT / "weights"

DEFAULT_GRASP_WEIGHTS = {"oracle": WEIGHTS / "grasp_kgpn", "end2end": WEIGHTS / "grasp_end2end"}
