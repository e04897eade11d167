"""Strict run configuration: JSON types only, no unknown keys, ranges checked, --set overrides."""

import json
from pathlib import Path

import pytest

from hitlgrasp.config import ConfigError, apply_overrides, load_run_config, parse_override
from hitlgrasp.models.grasp_detector import GraspRunConfig


def test_defaults_and_file_and_overrides_merge_in_that_order(tmp_path: Path):
    path = tmp_path / "c.json"
    path.write_text(json.dumps({"model": {"use_k": False}, "train": {"lr": 0.01, "epochs": 2}}))
    config = load_run_config(GraspRunConfig, path, ["train.lr=5e-4", "model.channels=[8, 16]"])
    assert config.model.use_k is False and config.train.epochs == 2 and config.train.lr == 5e-4
    assert config.model.channels == (8, 16) and config.model.width == 320  # untouched keys keep defaults


@pytest.mark.parametrize(("data", "words"), [
    ({"model": {"use_k": "false"}}, "model.use_k: input should be a valid boolean"),
    ({"train": {"lr": "1e-3"}}, "train.lr: input should be a valid number"),
    ({"train": {"lr": -1}}, "train.lr: input should be greater than 0"),
    ({"train": {"epochs": 0}}, "train.epochs"),
    ({"train": {"batch_size": 2.5}}, "train.batch_size"),
    ({"model": {"wings": 2}}, "model.wings: unknown key"),
    ({"optimiser": {}}, "optimiser: unknown key"),
    ({"train": {"train_k": "random"}}, "train.train_k"),
    ({"model": {"flip_test": True}}, "model.flip_test: unknown key (it is eval.flip_test now)"),
])
def test_every_bad_value_names_its_key(tmp_path: Path, data: dict, words: str):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ConfigError) as err:
        load_run_config(GraspRunConfig, path)
    assert words in str(err.value) and str(path) in str(err.value)
    assert len(str(err.value).splitlines()) == 1


def test_files_that_are_not_json_objects(tmp_path: Path):
    for content in (b"[1]", b"{not json", b"\xff\xfe"):
        path = tmp_path / "c.json"
        path.write_bytes(content)
        with pytest.raises(ConfigError):
            load_run_config(GraspRunConfig, path)


def test_override_values_are_json_or_plain_strings():
    assert parse_override("train.lr=5e-4") == (["train", "lr"], 5e-4)
    assert parse_override("model.backbone=compact") == (["model", "backbone"], "compact")
    assert parse_override("train.max_minutes=null") == (["train", "max_minutes"], None)
    for bad in ("lr=1", "train.lr", ".lr=1", "train.=1"):
        with pytest.raises(ConfigError, match="SECTION.KEY=VALUE"):
            parse_override(bad)
    base = {"train": {"lr": 1.0}}
    assert apply_overrides(base, ["train.seed=3"]) == {"train": {"lr": 1.0, "seed": 3}}
    assert base == {"train": {"lr": 1.0}}  # not changed in place
    with pytest.raises(ConfigError, match="not a section"):
        apply_overrides({"train": 1}, ["train.lr=1"])
