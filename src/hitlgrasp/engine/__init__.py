"""The shared training engine: resumable checkpoints, progress, validation, seeding, torchrun DDP."""
