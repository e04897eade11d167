"""BERT's encoder layers run outside Hugging Face's modules, for inference.

A person's correction is one short sentence, and Hugging Face's BERT spends most of its time on one such
sentence in Python between small matrix products. ``nn.TransformerEncoderLayer`` in eval mode runs a whole
layer as one native call (the fused path), with the same arithmetic: post-norm, exact GELU, the same
weights. This gives BERT's hidden states up to float rounding in about three quarters of the time (one
sentence, timed alone on a 2-core CPU). The layers
share every weight with the BERT model but the query, key and value matrices, which the fused layer wants
as one; those are copied again whenever a weight of BERT changes.

On one sentence those matrix products are bound by reading the 42 MB of weights, not by arithmetic. Where
PyTorch has fbgemm's half-precision product (x86 CPUs; ``models/half_weights.py``), :class:`HalfWeightLayer`
keeps each layer's four matrices as packed half-precision copies: MiniLM's six layers take about 6 ms on one
sentence instead of 9.7, and the last layer's vectors move by about 5e-4 of their norm.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from hitlgrasp.models.fast_inference import weights_state
from hitlgrasp.models.half_weights import available as half_weights_available
from hitlgrasp.models.half_weights import linear as half_linear
from hitlgrasp.models.half_weights import pack as half_pack


def supported(config) -> bool:
    """Whether a BERT configuration is one the fused layers compute exactly."""
    return (config.hidden_act == "gelu" and getattr(config, "position_embedding_type", "absolute") == "absolute"
            and not getattr(config, "is_decoder", False))


def stacked_qkv(bert_layer: nn.Module) -> tuple[Tensor, Tensor]:
    """The layer's query, key and value projections as one weight and bias (a copy), as fused layers take them."""
    heads = bert_layer.attention.self
    return (torch.cat([heads.query.weight, heads.key.weight, heads.value.weight]),
            torch.cat([heads.query.bias, heads.key.bias, heads.value.bias]))


def fused_layer(bert_layer: nn.Module, config) -> nn.TransformerEncoderLayer:
    """One BERT layer as ``nn.TransformerEncoderLayer``, sharing its weights but the stacked query, key and
    value projection."""
    attention = bert_layer.attention
    layer = nn.TransformerEncoderLayer(config.hidden_size, config.num_attention_heads, config.intermediate_size,
                                       dropout=0.0, activation="gelu", layer_norm_eps=config.layer_norm_eps,
                                       batch_first=True, norm_first=False)
    weight, bias = stacked_qkv(bert_layer)
    with torch.no_grad():
        layer.self_attn.in_proj_weight.copy_(weight)
        layer.self_attn.in_proj_bias.copy_(bias)
    layer.self_attn.in_proj_weight.requires_grad_(False)
    layer.self_attn.in_proj_bias.requires_grad_(False)
    for mine, theirs in ((layer.self_attn.out_proj, attention.output.dense), (layer.norm1, attention.output.LayerNorm),
                         (layer.linear1, bert_layer.intermediate.dense), (layer.linear2, bert_layer.output.dense),
                         (layer.norm2, bert_layer.output.LayerNorm)):
        mine.weight, mine.bias = theirs.weight, theirs.bias
    return layer.eval()


class HalfWeightLayer:
    """One BERT layer with its matrices packed in half precision for fbgemm (inference only; the layer norms
    are BERT's own modules, shared). Called as ``nn.TransformerEncoderLayer`` is."""

    def __init__(self, bert_layer: nn.Module, config):
        attention = bert_layer.attention
        self.qkv = half_pack(*stacked_qkv(bert_layer))
        self.out, self.up, self.down = (half_pack(m.weight, m.bias) for m in (
            attention.output.dense, bert_layer.intermediate.dense, bert_layer.output.dense))
        self.norm1, self.norm2 = attention.output.LayerNorm, bert_layer.output.LayerNorm
        self.heads = config.num_attention_heads

    def __call__(self, x: Tensor, src_key_padding_mask: Tensor | None = None) -> Tensor:
        n, t, d = x.shape
        q, k, v = half_linear(x, self.qkv).view(n, t, 3, self.heads, d // self.heads).permute(2, 0, 3, 1, 4).unbind(0)
        mask = None if src_key_padding_mask is None else ~src_key_padding_mask[:, None, None, :]
        attended = F.scaled_dot_product_attention(q, k, v, attn_mask=mask).transpose(1, 2).reshape(n, t, d)
        x = self.norm1(x + half_linear(attended, self.out))
        return self.norm2(x + half_linear(F.gelu(half_linear(x, self.up)), self.down))


class FusedBert:
    """Hidden states of a Hugging Face BERT model (embeddings, then every layer) through fused layers, or with
    ``half_weights`` (the default where fbgemm has it) through :class:`HalfWeightLayer`; for use without
    gradients and with the model in eval mode."""

    def __init__(self, bert: nn.Module, half_weights: bool | None = None):
        self.bert = bert
        self.half_weights = half_weights_available() if half_weights is None else half_weights
        self._layers: tuple[tuple, list] | None = None

    def use_half_weights(self, on: bool) -> None:
        """Switch between :class:`HalfWeightLayer` and the fused fp32 layers; the layers are built anew."""
        self.half_weights, self._layers = on, None

    def _state(self) -> tuple:
        return weights_state(self.bert.encoder.parameters())

    def layers(self) -> list:
        state = self._state()
        if self._layers is None or self._layers[0] != state:
            weight = next(self.bert.encoder.parameters())  # fbgemm's product takes 32-bit floats on the CPU
            half = self.half_weights and weight.device.type == "cpu" and weight.dtype == torch.float32
            make = HalfWeightLayer if half else fused_layer
            self._layers = (state, [make(layer, self.bert.config) for layer in self.bert.encoder.layer])
        return self._layers[1]

    def hidden_states(self, input_ids: Tensor, attention_mask: Tensor, token_type_ids: Tensor | None = None
                      ) -> list[Tensor]:
        """The embeddings' output and every layer's, as ``output_hidden_states`` gives them (padded positions
        aside, which nothing reads)."""
        x = self.bert.embeddings(input_ids=input_ids, token_type_ids=token_type_ids)
        padding = ~attention_mask.bool()
        mask = padding if bool(padding.any()) else None
        states = [x]
        for layer in self.layers():
            x = layer(x, src_key_padding_mask=mask)
            states.append(x)
        return states
