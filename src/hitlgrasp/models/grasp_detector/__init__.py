"""The two-stage grasp detector (MultiGrasp) and its language-conditioned variant (K-GPN)."""

from hitlgrasp.models.grasp_detector.config import GraspDetectorConfig
from hitlgrasp.models.grasp_detector.model import GraspDetector, GraspPrediction

__all__ = ["GraspDetector", "GraspDetectorConfig", "GraspPrediction"]
