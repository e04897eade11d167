"""Trainable models; each builds from a config, returns losses in training and structures in prediction."""
