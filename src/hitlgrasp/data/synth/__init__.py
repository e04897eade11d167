"""A pybullet generator of cluttered, fully labelled tabletop scenes in the VMRD layout."""
