import pytest
import torch

from hitlgrasp.language.text_encoders import BertSentenceEncoder

TEXTS = ["toothpaste on box", "can you hand me the mug that sits on the carton to the left of the apple?"]


@pytest.fixture(scope="module")
def encoder() -> BertSentenceEncoder:
    return BertSentenceEncoder(None).eval()


def _hugging_face(encoder: BertSentenceEncoder, texts: list[str]):
    """The encoding through Hugging Face's own layers (the path that gradients take)."""
    with torch.enable_grad():
        return [t.detach() for t in encoder.encode(texts)]


@pytest.mark.parametrize("pooling", ["cls", "mean"])
def test_fused_layers_give_bert_own_vectors_for_a_padded_batch(encoder, pooling):
    encoder.pooling = pooling
    try:
        with torch.no_grad():
            pooled, tokens, mask = encoder.encode(TEXTS)
        ref_pooled, ref_tokens, ref_mask = _hugging_face(encoder, TEXTS)
    finally:
        encoder.pooling = "cls"
    assert encoder._fused._layers is not None  # the fused path ran
    assert torch.equal(mask, ref_mask) and not mask[0].all()  # the short sentence is padded
    assert torch.allclose(pooled, ref_pooled, atol=1e-4)
    assert torch.allclose(tokens[mask], ref_tokens[mask], atol=1e-4)


def test_a_changed_weight_is_used_by_the_fused_layers(encoder):
    query = encoder.bert.encoder.layer[2].attention.self.query.weight
    saved = query.detach().clone()
    try:
        with torch.no_grad():
            before = encoder.encode(TEXTS[:1])[0]
            query.mul_(1.5)
            after = encoder.encode(TEXTS[:1])[0]
        assert not torch.allclose(before, after, atol=1e-3)
        assert torch.allclose(after, _hugging_face(encoder, TEXTS[:1])[0], atol=1e-4)
    finally:
        with torch.no_grad():
            query.copy_(saved)
