"""The engine's training settings (the ``train`` section of every run config); no torch, so that the
command line can list and check configurations quickly."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from hitlgrasp.config import Section

Positive = Annotated[float, Field(gt=0)]
Count = Annotated[int, Field(ge=1)]


class TrainSettings(Section):
    """The engine's own settings (the ``train`` section); a task may subclass it with its own keys."""

    epochs: Count = 8
    batch_size: Count = 4
    lr: Positive = 1e-3
    weight_decay: Annotated[float, Field(ge=0)] = 1e-4
    warmup_steps: Annotated[int, Field(ge=0)] = 100
    seed: int = 0
    grad_clip: Positive = 10.0
    max_minutes: Positive | None = None  # stop (and checkpoint) once this much training time is spent
    checkpoint_minutes: Positive = 5.0
    limit_batches: Count | None = None  # per epoch, for smoke runs
    # validate (and maybe keep as best) every this many steps too, not only after each epoch
    validate_every_steps: Count | None = None
    # validate and keep as "best" an exponential moving average of the weights (None: the weights themselves)
    average_decay: Annotated[float, Field(gt=0, lt=1)] | None = None
    # start a new run from these weights (a checkpoint stem or run folder) instead of a random init
    init_from: str | None = None
