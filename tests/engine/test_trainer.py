import json
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from safetensors.torch import load_file

from hitlgrasp.data.grasp_dataset import GraspDataset
from hitlgrasp.engine.checkpoint import CheckpointError, load_checkpoint, read_info, save_checkpoint
from hitlgrasp.engine.trainer import Trainer, epoch_order, learning_rate
from hitlgrasp.models.grasp_detector import GraspDetector
from hitlgrasp.models.grasp_detector.training import GraspTask
from tiny import SAMPLE_SIM, tiny_config, tiny_run, tiny_settings


@pytest.fixture(scope="module")
def data():
    cfg = tiny_config()
    return GraspDataset(SAMPLE_SIM, None, cfg.width, cfg.height)


def train(data, out: Path, **settings):
    return Trainer(GraspTask(tiny_run(train=settings), data), data, out, progress=False).fit()


def test_checkpoints_written_and_resumed(data, tmp_path: Path):
    info = train(data, tmp_path, epochs=1)
    assert info["global_step"] == 2 and info["epoch"] == 1
    for name in ("last", "best"):
        assert (tmp_path / f"{name}.safetensors").exists() and (tmp_path / f"{name}.json").exists()
    assert "R@1" in read_info(tmp_path / "last")["history"][0]
    info = train(data, tmp_path, epochs=2)  # picks up after epoch 1
    assert info["global_step"] == 4 and len(info["history"]) == 2


def test_same_seed_same_weights(data, tmp_path: Path):
    train(data, tmp_path / "a")
    train(data, tmp_path / "b")
    a, b = load_file(str(tmp_path / "a" / "last.safetensors")), load_file(str(tmp_path / "b" / "last.safetensors"))
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_interrupted_training_resumes_mid_epoch(data, tmp_path: Path):
    train(data, tmp_path / "full", limit_batches=4)
    # a stop after 2 batches (time budget reached), then a resume, gives the same weights as no stop
    train(data, tmp_path / "cut", limit_batches=4, max_minutes=1e-9)
    assert read_info(tmp_path / "cut" / "last")["step_in_epoch"] == 1
    train(data, tmp_path / "cut", limit_batches=4)
    a = load_file(str(tmp_path / "full" / "last.safetensors"))
    b = load_file(str(tmp_path / "cut" / "last.safetensors"))
    assert all(torch.allclose(a[k].float(), b[k].float()) for k in a if k.startswith("model."))


def test_checkpoint_errors_are_clear(tmp_path: Path):
    model = GraspDetector(tiny_config())
    with pytest.raises(CheckpointError, match="not found"):
        load_checkpoint(tmp_path / "missing", model)
    save_checkpoint(tmp_path / "other", GraspDetector(tiny_config(head_dim=16)), {})
    with pytest.raises(CheckpointError, match="does not fit"):
        load_checkpoint(tmp_path / "other", model)


def test_epoch_order_shards_evenly():
    a = epoch_order(10, 0, 0, 2, 0, 2)
    b = epoch_order(10, 0, 0, 2, 1, 2)
    assert len(a) == len(b) == 2
    assert not set(sum(a, [])) & set(sum(b, []))


def test_learning_rate_warms_up_and_decays():
    s = tiny_settings(warmup_steps=10, lr=1.0)
    assert learning_rate(s, 0, 100) == pytest.approx(0.1)
    assert learning_rate(s, 10, 100) == pytest.approx(1.0)
    assert learning_rate(s, 100, 100) == pytest.approx(0.1)


def _torchrun(out: Path, settings: dict | None = None) -> None:
    script = Path(__file__).with_name("ddp_train.py")
    args = [str(script), str(out)] + ([json.dumps(settings)] if settings else [])
    result = subprocess.run([sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node", "2",
                             *args], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]


def test_distributed_data_parallel_two_processes(tmp_path: Path):
    _torchrun(tmp_path)
    assert read_info(tmp_path / "last")["global_step"] == 2


def test_distributed_training_stops_at_the_time_budget_with_a_weight_average(tmp_path: Path):
    """The ranks share one clock (max_across), so both stop after the same step and neither waits forever."""
    _torchrun(tmp_path, {"max_minutes": 1e-9, "limit_batches": 4, "average_decay": 0.5})
    info = read_info(tmp_path / "last")
    assert info["global_step"] == 1 and info["step_in_epoch"] == 1
    assert any(k.startswith("average.") for k in load_file(str(tmp_path / "last.safetensors")))


def test_weight_average_is_validated_kept_as_best_and_resumed(data, tmp_path: Path):
    train(data, tmp_path / "full", limit_batches=4, average_decay=0.5)
    last = load_file(str(tmp_path / "full" / "last.safetensors"))
    best = load_file(str(tmp_path / "full" / "best.safetensors"))
    weights = [k[len("model."):] for k in last if k.startswith("model.")]
    assert all(torch.equal(best[f"model.{k}"], last[f"average.module.{k}"]) for k in weights)
    assert not all(torch.equal(best[f"model.{k}"], last[f"model.{k}"]) for k in weights)
    train(data, tmp_path / "cut", limit_batches=4, average_decay=0.5, max_minutes=1e-9)
    train(data, tmp_path / "cut", limit_batches=4, average_decay=0.5)
    resumed = load_file(str(tmp_path / "cut" / "last.safetensors"))
    assert all(torch.allclose(last[k].float(), resumed[k].float()) for k in last if k.startswith("average."))
