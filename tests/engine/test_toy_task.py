"""The engine on a toy task of its own (a two-layer regression), apart from any model of the package:
parameter groups, metric direction and validation every N steps."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch
from torch import Tensor, nn

from hitlgrasp.config import RunConfig, Section
from hitlgrasp.engine.checkpoint import read_info
from hitlgrasp.engine.settings import TrainSettings
from hitlgrasp.engine.trainer import ParameterGroup, Trainer, TrainingTask, learning_rate


class ToyModel(Section):
    hidden: int = 8


class ToyEval(Section):
    pass


class ToyConfig(RunConfig):
    model: ToyModel = ToyModel()
    train: TrainSettings = TrainSettings()
    eval: ToyEval = ToyEval()


def toy_data(n: int = 64) -> list[tuple[Tensor, Tensor]]:
    gen = torch.Generator().manual_seed(1)
    x = torch.randn(n, 3, generator=gen)
    y = x @ torch.tensor([[1.0], [-2.0], [0.5]])
    return list(zip(x, y))


class ToyTask(TrainingTask):
    """Regression; the "encoder" layer trains at a tenth of the rate, as a pretrained encoder would."""

    name = "toy"
    metric = "val_loss"
    metric_mode = "min"

    def __init__(self, config: ToyConfig, val: list[tuple[Tensor, Tensor]], scripted: list[float] | None = None):
        super().__init__(config)
        self.val, self.scripted, self.calls = val, scripted, 0

    def build_model(self) -> nn.Module:
        h = self.config.model.hidden
        return nn.Sequential(nn.Linear(3, h), nn.Tanh(), nn.Linear(h, 1))

    def parameter_groups(self, model: nn.Module) -> list[ParameterGroup]:
        return [ParameterGroup("encoder", list(model[0].parameters()), lr_scale=0.1),
                ParameterGroup("head", list(model[2].parameters()))]

    def batch_loss(self, model: nn.Module, batch, generator: torch.Generator) -> dict[str, Tensor]:
        x, y = torch.stack([b[0] for b in batch]), torch.stack([b[1] for b in batch])
        return {"mse": nn.functional.mse_loss(model(x), y)}

    def validate(self, model: nn.Module) -> dict[str, float]:
        self.calls += 1
        if self.scripted is not None:
            return {"val_loss": self.scripted[self.calls - 1]}
        with torch.no_grad():
            x, y = torch.stack([b[0] for b in self.val]), torch.stack([b[1] for b in self.val])
            return {"val_loss": float(nn.functional.mse_loss(model(x), y))}


def settings(**overrides) -> TrainSettings:
    return TrainSettings(**({"epochs": 3, "batch_size": 8, "lr": 0.02, "warmup_steps": 0, "weight_decay": 0.0}
                            | overrides))


def fit(out: Path, task: ToyTask, data) -> dict:
    return Trainer(task, data, out, progress=False).fit()


def test_toy_task_learns_and_keeps_the_lowest_loss(tmp_path: Path):
    data = toy_data()
    task = ToyTask(ToyConfig(train=settings(epochs=10, lr=0.05)), data)
    info = fit(tmp_path, task, data)
    losses = [h["val_loss"] for h in info["history"]]
    assert losses[-1] < losses[0] / 2
    assert info["best_metric"] == min(losses) and info["metric_mode"] == "min"
    assert read_info(tmp_path / "best")["best_metric"] == min(losses)


@pytest.mark.parametrize(("mode", "kept_at"), [("min", 2), ("max", 1)])
def test_metric_direction_decides_which_checkpoint_is_best(tmp_path: Path, mode: str, kept_at: int):
    data = toy_data()
    task = ToyTask(ToyConfig(train=settings()), data, scripted=[3.0, 1.0, 2.0])
    task.metric_mode = mode
    fit(tmp_path, task, data)
    best = read_info(tmp_path / "best")
    assert best["epoch"] == kept_at and best["best_metric"] == (1.0 if mode == "min" else 3.0)


def test_parameter_groups_train_at_their_own_share_of_the_schedule(tmp_path: Path):
    data = toy_data()
    config = ToyConfig(train=settings(epochs=1, warmup_steps=3))
    before = ToyTask(config, data).build_model()
    fit(tmp_path, ToyTask(config, data), data)
    groups = read_info(tmp_path / "last")["optimizer"]["param_groups"]
    assert [g["name"] for g in groups] == ["encoder", "head"]
    rate = learning_rate(config.train, 7, 8)  # the last of 8 steps set this rate
    assert groups[1]["lr"] == pytest.approx(rate) and groups[0]["lr"] == pytest.approx(0.1 * rate)
    from safetensors.torch import load_file

    after = load_file(str(tmp_path / "last.safetensors"))
    moved_encoder = (after["model.0.weight"] - before[0].weight.detach()).abs().mean()
    assert moved_encoder > 0  # the encoder trains, slowly, and is not frozen


def test_validation_every_n_steps_as_well_as_every_epoch(tmp_path: Path):
    data = toy_data(48)  # 6 batches per epoch
    info = fit(tmp_path, ToyTask(ToyConfig(train=settings(epochs=2, validate_every_steps=4)), data), data)
    assert [h["global_step"] for h in info["history"]] == [4, 6, 8, 12]
    resumed = json.loads((tmp_path / "last.json").read_text())
    assert resumed["global_step"] == 12
