"""One-stage visual grounding: a sentence about the scene to the box of the object it means."""
