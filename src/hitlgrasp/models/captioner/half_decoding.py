"""One beam-search step of the meshed decoder with its matrices packed in half precision (fbgemm), for inference.

Each step multiplies a handful of rows (the image's beams) by every decoder matrix, so the step is bound by
reading the weights, as BERT's layers on one sentence are (``models/half_weights.py``): fbgemm's packed
half-precision copies halve the bytes and skip MKL's re-layout on every call. The cross-attention's output
projection and each encoder layer's gate on it are folded into one matrix per encoder layer (the gate reads a
linear function of the same attended values), so that each product is one packed call. Logits move by the
weights' rounding, about 1e-3 of their size; the layer norms are the model's own modules.
"""

from __future__ import annotations

import math
from typing import Any

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from hitlgrasp.models.half_weights import linear as half_linear
from hitlgrasp.models.half_weights import pack as half_pack


class HalfWeightDecoderLayer:
    """A :class:`~hitlgrasp.models.captioner.model.MeshedDecoderLayer`'s step with packed half-precision matrices."""

    def __init__(self, layer: nn.Module, encoder_layers: int):
        self_attention, cross = layer.self_attention, layer.cross_attention
        d = cross.embed_dim
        self.heads, self.layers, self.d = cross.num_heads, encoder_layers, d
        self.self_qkv = half_pack(self_attention.in_proj_weight, self_attention.in_proj_bias)
        self.self_out = half_pack(self_attention.out_proj.weight, self_attention.out_proj.bias)
        self.cross_query = half_pack(cross.in_proj_weight[:d], cross.in_proj_bias[:d])
        w_out, b_out = cross.out_proj.weight, cross.out_proj.bias
        self.gate_state = half_pack(torch.cat([g.weight[:, :d] for g in layer.gates]),
                                    torch.cat([g.bias for g in layer.gates]))
        # per encoder layer: the attended values' output projection c, then the gate's term on c, from the same input
        self.out_and_gate = [half_pack(torch.cat([w_out, g.weight[:, d:] @ w_out]),
                                       torch.cat([b_out, g.weight[:, d:] @ b_out])) for g in layer.gates]
        body = layer.feedforward.body
        self.up, self.down = half_pack(body[0].weight, body[0].bias), half_pack(body[3].weight, body[3].bias)
        self.norm_self, self.norm_cross, self.norm_out = layer.norm_self, layer.norm_cross, layer.feedforward.norm

    def step(self, y: Tensor, cache: tuple[Tensor, Tensor] | None, allowed: Tensor, keys: Tensor, values: Tensor
             ) -> tuple[Tensor, tuple[Tensor, Tensor]]:
        """As ``MeshedDecoderLayer.step`` with its projected memory's ``keys`` and ``values``; ``allowed`` is
        (B, 1, 1, R), False at padded regions."""
        b, d, heads, layers = y.shape[0], self.d, self.heads, self.layers
        q, k, v = (x.view(b, 1, heads, -1).transpose(1, 2) for x in half_linear(y, self.self_qkv).chunk(3, -1))
        if cache is not None:
            k, v = torch.cat([cache[0], k], 2), torch.cat([cache[1], v], 2)
        attended = F.scaled_dot_product_attention(q, k, v).transpose(1, 2).reshape(b, 1, d)
        s = self.norm_self(y + half_linear(attended, self.self_out)).view(b, d)
        query = half_linear(s, self.cross_query).view(b, heads, 1, -1).repeat(1, layers, 1, 1)
        out = F.scaled_dot_product_attention(query, keys, values, attn_mask=allowed)  # (B, L * heads, 1, d_head)
        out = out.reshape(b, layers, d)  # each encoder layer's heads side by side
        gate_state = half_linear(s, self.gate_state).view(b, layers, d)
        mixed = 0
        for i, packed in enumerate(self.out_and_gate):
            c, gate_cross = half_linear(out[:, i], packed).split(d, -1)
            mixed = mixed + torch.sigmoid(gate_state[:, i] + gate_cross) * c
        x = self.norm_cross(s + mixed / math.sqrt(layers))
        x = self.norm_out(x + half_linear(F.relu(half_linear(x, self.up)), self.down))
        return x.view(b, 1, d), (k, v)


class HalfWeightDecoder:
    """Every decoder layer's :class:`HalfWeightDecoderLayer` and the output projection, packed from ``model``
    (a copy: :meth:`Captioner.half_decoder` packs again when a weight changes)."""

    def __init__(self, model: Any):
        with torch.no_grad():
            self.layers = [HalfWeightDecoderLayer(layer, len(model.encoder)) for layer in model.decoder]
            self.out = half_pack(model.out.weight, model.out.bias)

    def step_logits(self, y: Tensor, caches: list, region_padding: Tensor, memory: list
                    ) -> tuple[Tensor, list[tuple[Tensor, Tensor]]]:
        """(B, vocabulary) logits for the embedded new position ``y`` (B, 1, d) and the grown caches."""
        allowed = ~region_padding[:, None, None, :]
        grown = []
        for layer, cache, projected in zip(self.layers, caches, memory):
            y, cache = layer.step(y, cache, allowed, projected.keys, projected.values)
            grown.append(cache)
        return half_linear(y, self.out)[:, 0], grown
