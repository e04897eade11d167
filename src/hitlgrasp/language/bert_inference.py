"""BERT's encoder layers run as PyTorch's own Transformer layers, for inference.

A person's correction is one short sentence, and Hugging Face's BERT spends most of its time on one such
sentence in Python between small matrix products. ``nn.TransformerEncoderLayer`` in eval mode runs a whole
layer as one native call (the fused path), with the same arithmetic: post-norm, exact GELU, the same
weights. This gives BERT's hidden states up to float rounding in about three quarters of the time (one
sentence, timed alone on a 2-core CPU). The layers
share every weight with the BERT model but the query, key and value matrices, which the fused layer wants
as one; those are copied again whenever a weight of BERT changes.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn


def supported(config) -> bool:
    """Whether a BERT configuration is one the fused layers compute exactly."""
    return (config.hidden_act == "gelu" and getattr(config, "position_embedding_type", "absolute") == "absolute"
            and not getattr(config, "is_decoder", False))


def fused_layer(bert_layer: nn.Module, config) -> nn.TransformerEncoderLayer:
    """One BERT layer as ``nn.TransformerEncoderLayer``, sharing its weights but the stacked query, key and
    value projection."""
    attention = bert_layer.attention
    layer = nn.TransformerEncoderLayer(config.hidden_size, config.num_attention_heads, config.intermediate_size,
                                       dropout=0.0, activation="gelu", layer_norm_eps=config.layer_norm_eps,
                                       batch_first=True, norm_first=False)
    heads = attention.self
    with torch.no_grad():
        layer.self_attn.in_proj_weight.copy_(torch.cat([heads.query.weight, heads.key.weight, heads.value.weight]))
        layer.self_attn.in_proj_bias.copy_(torch.cat([heads.query.bias, heads.key.bias, heads.value.bias]))
    layer.self_attn.in_proj_weight.requires_grad_(False)
    layer.self_attn.in_proj_bias.requires_grad_(False)
    for mine, theirs in ((layer.self_attn.out_proj, attention.output.dense), (layer.norm1, attention.output.LayerNorm),
                         (layer.linear1, bert_layer.intermediate.dense), (layer.linear2, bert_layer.output.dense),
                         (layer.norm2, bert_layer.output.LayerNorm)):
        mine.weight, mine.bias = theirs.weight, theirs.bias
    return layer.eval()


class FusedBert:
    """Hidden states of a Hugging Face BERT model (embeddings, then every layer) through fused layers; for
    use without gradients and with the model in eval mode."""

    def __init__(self, bert: nn.Module):
        self.bert = bert
        self._layers: tuple[tuple, list[nn.TransformerEncoderLayer]] | None = None

    def _state(self) -> tuple:
        return tuple((t.data_ptr(), t._version, t.dtype, t.device) for t in self.bert.encoder.parameters())

    def layers(self) -> list[nn.TransformerEncoderLayer]:
        state = self._state()
        if self._layers is None or self._layers[0] != state:
            self._layers = (state, [fused_layer(layer, self.bert.config) for layer in self.bert.encoder.layer])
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
