"""hitlgrasp: human-in-the-loop robotic grasping with a language scene representation."""

__version__ = "0.1.0"
