"""The two-stage grasp detector (MultiGrasp) and its language-conditioned variant (K-GPN)."""

from __future__ import annotations

from typing import Any

from hitlgrasp.models.grasp_detector.config import GraspDetectorConfig, GraspRunConfig

__all__ = ["GraspDetector", "GraspDetectorConfig", "GraspPrediction", "GraspRunConfig"]


def __getattr__(name: str) -> Any:
    """The torch model classes load on first use, so that the registry can list the task without torch."""
    if name in ("GraspDetector", "GraspPrediction"):
        from hitlgrasp.models.grasp_detector import model

        return getattr(model, name)
    raise AttributeError(name)
