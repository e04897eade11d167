"""The paper's experiments, reproduced from the committed weights."""
