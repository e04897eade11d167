"""One training loop for every model: seeded, resumable, with progress, validation and torchrun DDP.

A model plugs in through a :class:`TrainingTask`; checkpoints go to ``OUT/last``
(resumed automatically) and ``OUT/best`` (the best validation metric, higher or lower
as the task says).
"""

from __future__ import annotations

import math
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import torch
from torch import Tensor, nn
from torch.nn.parallel import DistributedDataParallel
from torch.optim.swa_utils import AveragedModel, get_ema_multi_avg_fn
from tqdm import tqdm

from hitlgrasp.config import RunConfig
from hitlgrasp.engine import distributed
from hitlgrasp.engine.checkpoint import CheckpointError, load_checkpoint, paths, read_info, save_checkpoint
from hitlgrasp.engine.settings import TrainSettings
from hitlgrasp.registry import checkpoint_stem


@dataclass
class ParameterGroup:
    """Parameters trained at ``lr_scale`` times the schedule's rate (a pretrained encoder at 0.1, say)."""

    name: str
    params: list[nn.Parameter]
    lr_scale: float = 1.0
    weight_decay: float | None = None  # None: the settings' weight decay


class TrainingTask(ABC):
    """What the engine needs of a model family: build it, a loss per batch, and a validation."""

    name: str
    metric: str
    metric_mode: Literal["max", "min"] = "max"  # "min" keeps the checkpoint with the lowest metric (a loss)

    def __init__(self, config: RunConfig):
        self.config = config

    @property
    def settings(self) -> TrainSettings:
        return self.config.train  # type: ignore[return-value]

    @abstractmethod
    def build_model(self) -> nn.Module: ...

    @abstractmethod
    def batch_loss(self, model: nn.Module, batch: list[Any], generator: torch.Generator) -> dict[str, Tensor]: ...

    @abstractmethod
    def validate(self, model: nn.Module) -> dict[str, float]: ...

    def parameter_groups(self, model: nn.Module) -> list[ParameterGroup]:
        """One group at the full rate; override to train parts at their own rates."""
        return [ParameterGroup("all", [p for p in model.parameters() if p.requires_grad])]

    def better(self, value: float, best: float | None) -> bool:
        return best is None or (value > best if self.metric_mode == "max" else value < best)


def learning_rate(settings: TrainSettings, step: int, total: int, elapsed_s: float = 0.0) -> float:
    """Linear warm-up, then cosine decay to a tenth, finishing at the last step or at the time budget;
    each parameter group trains at this rate times its own ``lr_scale``."""
    if step < settings.warmup_steps:
        return settings.lr * (step + 1) / settings.warmup_steps
    progress = (step - settings.warmup_steps) / max(1, total - settings.warmup_steps)
    if settings.max_minutes:
        progress = max(progress, elapsed_s / (settings.max_minutes * 60))
    progress = min(1.0, progress)
    return settings.lr * (0.1 + 0.9 * 0.5 * (1 + math.cos(math.pi * progress)))


def epoch_order(size: int, seed: int, epoch: int, world: int, rank: int, batch_size: int) -> list[list[int]]:
    """This rank's batches for one epoch; every rank gets the same number."""
    gen = torch.Generator().manual_seed(seed * 1000 + epoch)
    order = torch.randperm(size, generator=gen).tolist()
    per_rank = (size // (world * batch_size)) * batch_size
    if per_rank == 0:
        per_rank = max(1, size // world)
    mine = order[rank::world][:per_rank]
    return [mine[i:i + batch_size] for i in range(0, len(mine), batch_size)]


def build_optimizer(task: TrainingTask, model: nn.Module) -> torch.optim.AdamW:
    """AdamW over the task's parameter groups; each group remembers its name and rate scale."""
    s = task.settings
    groups = [{"params": g.params, "name": g.name, "lr_scale": g.lr_scale, "lr": s.lr * g.lr_scale,
               "weight_decay": s.weight_decay if g.weight_decay is None else g.weight_decay}
              for g in task.parameter_groups(model) if g.params]
    return torch.optim.AdamW(groups, lr=s.lr, weight_decay=s.weight_decay)


def set_learning_rate(optimizer: torch.optim.Optimizer, rate: float) -> None:
    for group in optimizer.param_groups:
        group["lr"] = rate * group.get("lr_scale", 1.0)


@dataclass
class Progress:
    """Where training stands; saved with every checkpoint so that a resumed run continues exactly."""

    epoch: int = 0
    step_in_epoch: int = 0
    global_step: int = 0
    seconds: float = 0.0
    best: float | None = None
    history: list[dict] = field(default_factory=list)


class Trainer:
    def __init__(self, task: TrainingTask, train_set: Any, out: Path, progress: bool = True):
        self.task, self.train_set, self.out, self.settings = task, train_set, Path(out), task.settings
        self.progress = progress

    def _info(self, state: Progress) -> dict:
        return {"task": self.task.name, "config": self.task.config.to_json(),
                "processes": distributed.world_size(), "epoch": state.epoch, "step_in_epoch": state.step_in_epoch,
                "global_step": state.global_step, "train_seconds": state.seconds, "best_metric": state.best,
                "metric": self.task.metric, "metric_mode": self.task.metric_mode, "history": state.history}

    def _resume(self, model: nn.Module, optimizer: torch.optim.Optimizer, generator: torch.Generator | None,
                averaged: AveragedModel | None) -> Progress:
        last = self.out / "last"
        if not paths(last)[1].exists():
            return Progress()
        held = read_info(last)
        if not isinstance(held, dict) or held.get("task") != self.task.name:
            raise CheckpointError(f"{last} is not a {self.task.name} training checkpoint; "
                                  f"use another --out or remove it")
        info = load_checkpoint(last, model, optimizer, generator, averaged)
        if distributed.is_main() and self.progress:
            print(f"resuming {self.task.name} from {last} at epoch {info['epoch'] + 1}, step {info['step_in_epoch']}")
        return Progress(info["epoch"], info["step_in_epoch"], info["global_step"], info["train_seconds"],
                        info["best_metric"], info["history"])

    def _validate_and_save(self, model: nn.Module, optimizer: torch.optim.Optimizer, generator: torch.Generator,
                           averaged: AveragedModel | None, state: Progress, loss: float) -> None:
        """Validate and save last and best; with weight averaging on, the average is what is validated and
        kept as best."""
        kept = averaged.module if averaged is not None else model
        was_training = kept.training
        kept.eval()
        metrics = self.task.validate(kept)
        kept.train(was_training)
        value = metrics.get(self.task.metric)
        state.history.append({"epoch": state.epoch, "step_in_epoch": state.step_in_epoch,
                              "global_step": state.global_step, "train_seconds": round(state.seconds, 1),
                              "loss": loss, **metrics})
        if self.progress:
            shown = ", ".join(f"{k} {v:.3g}" for k, v in metrics.items())
            print(f"{self.task.name} epoch {state.epoch}, step {state.global_step}: loss {loss:.3f}; {shown} "
                  f"({state.seconds / 60:.1f} min)")
        improved = value is not None and self.task.better(value, state.best)
        if improved:
            state.best = value
        save_checkpoint(self.out / "last", model, self._info(state), optimizer, generator, averaged)
        if improved or not paths(self.out / "best")[0].exists():
            save_checkpoint(self.out / "best", kept, self._info(state))

    def fit(self) -> dict:
        distributed.setup()
        world, rank = distributed.world_size(), distributed.rank()
        s = self.settings
        torch.manual_seed(s.seed)
        model = self.task.build_model()
        optimizer = build_optimizer(self.task, model)
        generator = torch.Generator().manual_seed(s.seed * 7919 + rank)
        averaged = (AveragedModel(model, multi_avg_fn=get_ema_multi_avg_fn(s.average_decay), use_buffers=True)
                    if s.average_decay else None)
        state = self._resume(model, optimizer, generator if world == 1 else None, averaged)
        if s.init_from and state.global_step == 0:
            added = getattr(model, "added_keys", None)  # weights new to the architecture start as the model's own
            load_checkpoint(checkpoint_stem(Path(s.init_from)), model, may_lack=frozenset(added() if added else ()))
            if averaged is not None:
                averaged.module.load_state_dict(model.state_dict())
        wrapped = DistributedDataParallel(model) if world > 1 else model
        batches_per_epoch = len(epoch_order(len(self.train_set), s.seed, 0, world, rank, s.batch_size))
        if s.limit_batches:
            batches_per_epoch = min(batches_per_epoch, s.limit_batches)
        total = batches_per_epoch * s.epochs
        start, last_save, stopped = time.monotonic(), time.monotonic(), False
        seconds_before = state.seconds
        shown_loss = float("nan")

        def elapsed() -> float:
            return seconds_before + time.monotonic() - start

        def validate_now() -> None:
            nonlocal last_save
            if distributed.is_main():
                self._validate_and_save(model, optimizer, generator, averaged, state, shown_loss)
                last_save = time.monotonic()
            distributed.barrier()

        while state.epoch < s.epochs and not stopped:
            model.train()
            batches = epoch_order(len(self.train_set), s.seed, state.epoch, world, rank, s.batch_size)
            batches = batches[:batches_per_epoch]
            bar = tqdm(total=len(batches), initial=state.step_in_epoch,
                       desc=f"{self.task.name} epoch {state.epoch + 1}/{s.epochs}",
                       disable=not (self.progress and distributed.is_main()), leave=False)
            for indices in batches[state.step_in_epoch:]:
                set_learning_rate(optimizer, learning_rate(s, state.global_step, total, state.seconds))
                losses = self.task.batch_loss(wrapped, [self.train_set[i] for i in indices], generator)
                loss = sum(losses.values())
                shown_loss = float(loss.detach())
                optimizer.zero_grad(set_to_none=True)
                loss.backward()
                torch.nn.utils.clip_grad_norm_(model.parameters(), s.grad_clip)
                optimizer.step()
                if averaged is not None:
                    averaged.update_parameters(model)
                state.global_step += 1
                state.step_in_epoch += 1
                bar.update()
                bar.set_postfix(loss=f"{shown_loss:.3f}")
                state.seconds = distributed.max_across(elapsed())
                stopped = s.max_minutes is not None and state.seconds >= s.max_minutes * 60
                if stopped or state.step_in_epoch >= len(batches):
                    break  # the epoch's (or the budget's) own validation follows
                if s.validate_every_steps and state.global_step % s.validate_every_steps == 0:
                    validate_now()
                elif distributed.is_main() and time.monotonic() - last_save >= s.checkpoint_minutes * 60:
                    save_checkpoint(self.out / "last", model, self._info(state), optimizer, generator, averaged)
                    last_save = time.monotonic()
            bar.close()
            if state.step_in_epoch >= len(batches):
                state.epoch, state.step_in_epoch = state.epoch + 1, 0
            state.seconds = distributed.max_across(elapsed())
            validate_now()
        distributed.barrier()
        distributed.teardown()
        state.seconds = elapsed()
        return self._info(state)
