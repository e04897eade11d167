import copy

import pytest
import torch
from torch import nn

from hitlgrasp.language.bert_inference import FusedBert
from hitlgrasp.language.text_encoders import BertSentenceEncoder
from hitlgrasp.models.half_weights import available as half_weights_available

TEXTS = ["toothpaste on box", "can you hand me the mug that sits on the carton to the left of the apple?"]
# how far each inference path may move BERT's vectors, relative to their norm (half weights: their rounding)
TOLERANCE = {False: 1e-5, True: 2e-3}
PATHS = [False, pytest.param(True, marks=pytest.mark.skipif(not half_weights_available(),
                                                            reason="no fbgemm half-precision product here"))]


@pytest.fixture(scope="module")
def encoder() -> BertSentenceEncoder:
    return BertSentenceEncoder(None).eval()


@pytest.fixture(params=PATHS, ids=["fused", "half-weights"])
def half_weights(request, encoder):
    saved = encoder._fused.half_weights
    encoder._fused.half_weights, encoder._fused._layers = request.param, None
    yield request.param
    encoder._fused.half_weights, encoder._fused._layers = saved, None


def _hugging_face(encoder: BertSentenceEncoder, texts: list[str]):
    """The encoding through Hugging Face's own layers (the path that gradients take)."""
    with torch.enable_grad():
        return [t.detach() for t in encoder.encode(texts)]


def _close(mine: torch.Tensor, theirs: torch.Tensor, half_weights: bool) -> bool:
    return bool(((mine - theirs).norm(dim=-1) <= TOLERANCE[half_weights] * theirs.norm(dim=-1)).all())


@pytest.mark.parametrize("pooling", ["cls", "mean"])
def test_inference_layers_give_bert_own_vectors_for_a_padded_batch(encoder, half_weights, pooling):
    encoder.pooling = pooling
    try:
        with torch.no_grad():
            pooled, tokens, mask = encoder.encode(TEXTS)
        ref_pooled, ref_tokens, ref_mask = _hugging_face(encoder, TEXTS)
    finally:
        encoder.pooling = "cls"
    assert encoder._fused._layers is not None  # the inference path ran
    assert torch.equal(mask, ref_mask) and not mask[0].all()  # the short sentence is padded
    assert _close(pooled, ref_pooled, half_weights)
    assert _close(tokens[mask], ref_tokens[mask], half_weights)
    with torch.no_grad():  # padding changes nothing: the short sentence alone gives the same vectors
        alone = encoder.encode(TEXTS[:1])
    assert _close(alone[1][0], tokens[0, : alone[1].shape[1]], half_weights)


def test_a_changed_weight_is_used_by_the_inference_layers(encoder, half_weights):
    query = encoder.bert.encoder.layer[2].attention.self.query.weight
    saved = query.detach().clone()
    try:
        with torch.no_grad():
            before = encoder.encode(TEXTS[:1])[0]
            query.mul_(1.5)
            after = encoder.encode(TEXTS[:1])[0]
        assert not _close(after, before, True)
        assert _close(after, _hugging_face(encoder, TEXTS[:1])[0], half_weights)
    finally:
        with torch.no_grad():
            query.copy_(saved)


def test_half_weights_only_for_32_bit_weights_on_the_cpu(encoder):
    bert = copy.deepcopy(encoder.bert).double()  # fbgemm's product takes 32-bit floats: the fused layers instead
    assert all(isinstance(layer, nn.TransformerEncoderLayer) for layer in FusedBert(bert, half_weights=True).layers())
