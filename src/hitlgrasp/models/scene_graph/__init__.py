"""SceneGraph-Rep: scene-graph generation by iterative message passing, then RGCN graspability (paper App. A.3)."""
