"""The self-explaining captioner: a meshed-memory transformer over detected regions (paper Section 3.2)."""
