"""The seven pipelines of the paper's Table 1 and the asking robot, composed from the trained parts."""
