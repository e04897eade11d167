"""Plain data structures shared by every model (no torch)."""

from hitlgrasp.structures.grasp import Grasp, angle_class, angle_from_class, is_correct_grasp
from hitlgrasp.structures.scene import CLASSES, GraspLabel, Scene, SceneObject

__all__ = [
    "CLASSES",
    "Grasp",
    "GraspLabel",
    "Scene",
    "SceneObject",
    "angle_class",
    "angle_from_class",
    "is_correct_grasp",
]
