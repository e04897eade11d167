"""The grounding model with the packaged BERT: frozen or with its top layers trainable, and checkpoints
that keep only what training changed."""

from pathlib import Path

import pytest
import torch

from hitlgrasp.engine.checkpoint import load_checkpoint, save_checkpoint
from hitlgrasp.engine.trainer import build_optimizer
from hitlgrasp.language.text_encoders import BertSentenceEncoder, TextEncoderError
from hitlgrasp.models.grounding.model import GroundingModel
from hitlgrasp.models.grounding.training import GroundingTask
from tiny import tiny_grounding


@pytest.fixture(scope="module")
def frozen() -> GroundingModel:
    torch.manual_seed(0)
    return GroundingModel(tiny_grounding("bert").model)


def test_frozen_bert_stays_out_of_the_checkpoint_and_comes_back_from_its_folder(frozen, tmp_path: Path):
    assert frozen.text_frozen and not frozen.encoder_parameters()
    kept = frozen.checkpoint_state()
    assert not any(k.startswith("text_encoder.") for k in kept) and "text_proj.0.weight" in kept
    save_checkpoint(tmp_path / "g", frozen, {})
    torch.manual_seed(1)
    other = GroundingModel(tiny_grounding("bert").model)
    load_checkpoint(tmp_path / "g", other)
    assert torch.equal(other.text_proj[0].weight, frozen.text_proj[0].weight)
    assert torch.equal(other.text_encoder.bert.embeddings.word_embeddings.weight,
                       frozen.text_encoder.bert.embeddings.word_embeddings.weight)


def test_frozen_vectors_are_cached_and_equal_to_a_fresh_encoding(frozen):
    frozen.train()
    assert not frozen.text_encoder.training  # no dropout in a frozen encoder, so a cache is exact
    a = frozen.sentence_vectors(["toothpaste on box", "the mug on the carton"])
    with torch.no_grad():  # the inference path that the cache was filled by
        b = frozen.text_encoder(["the mug on the carton"])
    assert torch.allclose(a[1], b[0], atol=1e-5) and "toothpaste on box" in frozen._text_cache


def test_fine_tuned_top_layers_train_at_their_own_rate_and_are_checkpointed():
    config = tiny_grounding("bert", model={"bert_trainable_layers": 1}, train={"encoder_lr_scale": 0.1})
    task = GroundingTask(config, None)
    model = task.build_model()
    trainable = model.encoder_parameters()
    assert trainable and all(".layer.5." in n for n, p in model.text_encoder.bert.named_parameters()
                             if p.requires_grad)
    groups = build_optimizer(task, model).param_groups
    assert [g["name"] for g in groups] == ["grounding", "pretrained encoder"] and groups[1]["lr_scale"] == 0.1
    assert any(k.startswith("text_encoder.bert.encoder.layer.5.") for k in model.checkpoint_state())


def test_a_folder_that_is_not_bert_is_a_clear_error(tmp_path: Path):
    with pytest.raises(TextEncoderError, match="no config.json"):
        BertSentenceEncoder(str(tmp_path))


def test_any_local_bert_folder_works_through_the_same_option(tmp_path: Path):
    """A tiny randomly initialised BERT saved the Hugging Face way stands in for bert-base-uncased."""
    from transformers import BertConfig, BertModel, BertTokenizerFast

    from hitlgrasp.language.text_encoders import default_bert_path

    folder = tmp_path / "tiny-bert"
    BertModel(BertConfig(vocab_size=30522, hidden_size=32, num_hidden_layers=2, num_attention_heads=2,
                         intermediate_size=64)).save_pretrained(folder)
    BertTokenizerFast(vocab_file=str(default_bert_path() / "vocab.txt")).save_pretrained(folder)
    config = tiny_grounding("bert", model={"bert_path": str(folder), "bert_pooling": "cls"})
    model = GroundingModel(config.model)
    assert model.text_encoder.out_dim == 32
    assert model.encode_texts(["cup on box", "the mug"]).shape == (2, 16)


def test_a_full_sentence_cache_never_drops_a_sentence_of_the_batch(frozen, monkeypatch):
    import hitlgrasp.models.grounding.model as grounding_model

    monkeypatch.setattr(grounding_model, "TEXT_CACHE", 3)
    frozen._text_cache.clear()
    frozen.sentence_vectors(["a cup", "a box", "a pen"])
    vectors = frozen.sentence_vectors(["a cup", "a mug", "a knife", "a cup"])  # old hits, then new ones
    assert vectors.shape[0] == 4 and len(frozen._text_cache) == 3
    assert "a cup" in frozen._text_cache and "a box" not in frozen._text_cache


def test_name_neighbours_read_a_new_name_with_the_models_own_frozen_minilm(monkeypatch):
    import hitlgrasp.models.grounding.model as grounding_model

    model = GroundingModel(tiny_grounding("bert", model={"name_neighbours": {}}).model).eval()
    monkeypatch.setattr(grounding_model, "BertSentenceEncoder", None)  # no second MiniLM may be loaded
    assert model.sentences_as_read(["pick up the shipping box", "the gizmo on the box"]) == [
        "pick up the box", "the gizmo on the box"]


def test_name_neighbours_bring_their_own_minilm_to_a_transformer_outside_its_state_dict():
    config = tiny_grounding(model={"vocabulary": ("<pad>", "<unk>", "box", "on"), "name_neighbours": {}})
    model = GroundingModel(config.model).eval()
    keys = set(model.state_dict())
    assert model.sentences_as_read(["the shipping box on the box"]) == ["the box on the box"]
    assert set(model.state_dict()) == keys
