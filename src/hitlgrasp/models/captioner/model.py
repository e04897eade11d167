"""The meshed-memory transformer (M², Cornia et al. 2020) as the paper's explainer uses it.

The encoder attends over the regions with learned memory slots added to its keys and values, so that it can
bring in knowledge the regions do not hold; every encoder layer's output is kept. Each decoder layer reads all
of them through gated cross-attention (the "mesh"). Sentences come out of beam search with their
log-probability, which the robot keeps as its confidence in the explanation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from hitlgrasp.language.words import PAD, UNKNOWN, words
from hitlgrasp.models.box_geometry import PAIR_GEOMETRY, relative_geometry
from hitlgrasp.models.captioner.config import CaptionerConfig
from hitlgrasp.models.captioner.half_decoding import HalfWeightDecoder
from hitlgrasp.models.fast_inference import weights_state
from hitlgrasp.models.half_weights import available as half_weights_available
from hitlgrasp.models.region_detector.inputs import box_columns

BOS, EOS = "<bos>", "<eos>"
SPECIAL = (PAD, UNKNOWN, BOS, EOS)
PAD_ID, UNK_ID, BOS_ID, EOS_ID = range(4)


def caption_vocabulary(texts: list[str]) -> tuple[str, ...]:
    """The special tokens, then every word of the training targets, sorted."""
    return (*SPECIAL, *sorted({w for t in texts for w in words(t)} - set(SPECIAL)))


@dataclass
class Caption:
    text: str
    log_probability: float  # of the whole sentence, end token included

    @property
    def score(self) -> float:
        """The sentence's probability under the model: the robot's confidence in its explanation."""
        return math.exp(self.log_probability)


class ProjectedMemory(NamedTuple):
    """One decoder layer's projection of the encoder's outputs, computed once per decoding."""

    keys: Tensor  # (B, layers * heads, R, d_head): every encoder layer's keys, layer after layer
    values: Tensor
    gate_state: Tensor  # (layers * d, d): the gates' weights on the decoder state, stacked
    gate_bias: Tensor  # (layers * d,)
    gate_cross: Tensor  # (layers, d, d): the gates' weights on the cross-attended values, transposed


class FeedForward(nn.Module):
    def __init__(self, d: int, hidden: int, dropout: float):
        super().__init__()
        self.body = nn.Sequential(nn.Linear(d, hidden), nn.ReLU(inplace=True), nn.Dropout(dropout),
                                  nn.Linear(hidden, d), nn.Dropout(dropout))
        self.norm = nn.LayerNorm(d)

    def forward(self, x: Tensor) -> Tensor:
        return self.norm(x + self.body(x))


class MemoryAttention(nn.Module):
    """Multi-head self-attention over the regions whose keys and values also hold ``slots`` learned vectors."""

    def __init__(self, d: int, heads: int, slots: int, dropout: float):
        super().__init__()
        self.attention = nn.MultiheadAttention(d, heads, dropout=dropout, batch_first=True)
        self.memory_keys = nn.Parameter(torch.randn(1, slots, d) / math.sqrt(d)) if slots else None
        self.memory_values = nn.Parameter(torch.randn(1, slots, d) / math.sqrt(slots)) if slots else None
        self.norm, self.dropout = nn.LayerNorm(d), nn.Dropout(dropout)

    def forward(self, x: Tensor, padding: Tensor, bias: Tensor | None = None) -> Tensor:
        """``bias``: (B, heads, R, R) added to the region-to-region attention logits (the memory slots get
        none), or None."""
        keys, values, mask = x, x, padding
        b, slots = len(x), 0 if self.memory_keys is None else self.memory_keys.shape[1]
        if slots:
            keys = torch.cat([x, self.memory_keys.expand(b, -1, -1)], 1)
            values = torch.cat([x, self.memory_values.expand(b, -1, -1)], 1)
            mask = torch.cat([padding, padding.new_zeros(b, slots)], 1)
        attn_mask = None
        if bias is not None:  # one float mask: the bias, nothing for the slots, -inf for padded regions
            logits = F.pad(bias, (0, slots)).masked_fill(mask[:, None, None, :], float("-inf"))
            attn_mask, mask = logits.flatten(0, 1), None
        attended, _ = self.attention(x, keys, values, key_padding_mask=mask, attn_mask=attn_mask,
                                     need_weights=False)
        return self.norm(x + self.dropout(attended))


class GeometryBias(nn.Module):
    """Per layer and head, an attention bias from how each region's box lies relative to each other's
    (after the object relation transformer, Herdade et al. 2019, with signed offsets so that left and right
    differ): region i attends to region j more or less by where j is, not only by what both look like."""

    def __init__(self, heads: int, layers: int, hidden: int = 32):
        super().__init__()
        self.embed = nn.Sequential(nn.Linear(PAIR_GEOMETRY, hidden), nn.ReLU(inplace=True))
        self.per_layer = nn.ModuleList(nn.Linear(hidden, heads) for _ in range(layers))

    def forward(self, boxes: Tensor) -> list[Tensor]:
        """(B, R, 4) boxes (fractions of the image) -> one (B, heads, R, R) bias per encoder layer."""
        geometry = relative_geometry(boxes[:, :, None, :], boxes[:, None, :, :])
        embedded = self.embed(geometry.clamp(-10, 10))
        return [layer(embedded).permute(0, 3, 1, 2) for layer in self.per_layer]


class EncoderLayer(nn.Module):
    def __init__(self, config: CaptionerConfig):
        super().__init__()
        c = config
        self.attention = MemoryAttention(c.d_model, c.heads, c.memory_slots, c.dropout)
        self.feedforward = FeedForward(c.d_model, c.feedforward, c.dropout)

    def forward(self, x: Tensor, padding: Tensor, bias: Tensor | None = None) -> Tensor:
        return self.feedforward(self.attention(x, padding, bias))


class MeshedDecoderLayer(nn.Module):
    """Masked self-attention, then cross-attention to each encoder layer, mixed by learned sigmoid gates."""

    def __init__(self, config: CaptionerConfig):
        super().__init__()
        c = config
        self.self_attention = nn.MultiheadAttention(c.d_model, c.heads, dropout=c.dropout, batch_first=True)
        self.cross_attention = nn.MultiheadAttention(c.d_model, c.heads, dropout=c.dropout, batch_first=True)
        self.gates = nn.ModuleList(nn.Linear(2 * c.d_model, c.d_model) for _ in range(c.layers))
        self.norm_self, self.norm_cross = nn.LayerNorm(c.d_model), nn.LayerNorm(c.d_model)
        self.dropout = nn.Dropout(c.dropout)
        self.feedforward = FeedForward(c.d_model, c.feedforward, c.dropout)

    def project_memory(self, encoded: list[Tensor]) -> ProjectedMemory:
        """Every encoder layer's keys and values as this layer's cross-attention projects them, and the gates'
        weights stacked: decoding reuses them at every step instead of projecting the regions again, and
        attends to all encoder layers in one call."""
        attention = self.cross_attention
        _, w_k, w_v = attention.in_proj_weight.chunk(3)
        _, b_k, b_v = attention.in_proj_bias.chunk(3)
        stacked = torch.stack(encoded)  # (L, B, R, d)
        layers, b, r, d = stacked.shape
        heads = attention.num_heads

        def split(x: Tensor) -> Tensor:  # (L, B, R, d) -> (B, L * heads, R, d_head)
            return x.view(layers, b, r, heads, d // heads).permute(1, 0, 3, 2, 4).reshape(b, -1, r, d // heads)

        weights = torch.stack([gate.weight for gate in self.gates])  # (L, d, 2d): [state | cross-attended]
        return ProjectedMemory(split(F.linear(stacked, w_k, b_k)), split(F.linear(stacked, w_v, b_v)),
                               weights[:, :, :d].reshape(layers * d, d),
                               torch.cat([gate.bias for gate in self.gates]), weights[:, :, d:].transpose(1, 2))

    def _mesh_projected(self, s: Tensor, memory: ProjectedMemory, allowed: Tensor) -> Tensor:
        """The gated mix of the cross-attention to every encoder layer from :meth:`project_memory`: the
        same sum as the module path, with one query projection, one attention call and one output
        projection for all the layers."""
        attention = self.cross_attention
        b, t, d = s.shape
        layers, heads = memory.gate_cross.shape[0], attention.num_heads
        w_q, b_q = attention.in_proj_weight.chunk(3)[0], attention.in_proj_bias.chunk(3)[0]
        q = F.linear(s, w_q, b_q).view(b, t, heads, -1).transpose(1, 2).repeat(1, layers, 1, 1)
        out = F.scaled_dot_product_attention(q, memory.keys, memory.values, attn_mask=allowed)
        out = out.view(b, layers, heads, t, -1).permute(1, 0, 3, 2, 4).reshape(layers, b * t, d)
        c = attention.out_proj(out)  # (L, B*T, d)
        gate = F.linear(s.reshape(b * t, d), memory.gate_state, memory.gate_bias).view(b * t, layers, d)
        gate = torch.sigmoid(gate.transpose(0, 1) + torch.bmm(c, memory.gate_cross))
        return (gate * c).sum(0).view(b, t, d)

    def _mesh(self, s: Tensor, encoded: list[Tensor], region_padding: Tensor,
              memory: ProjectedMemory | None) -> Tensor:
        """Cross-attention to every encoder layer, mixed by the gates, then the feed-forward layer."""
        if memory is not None:
            mixed = self._mesh_projected(s, memory, ~region_padding[:, None, None, :])
        else:
            mixed = 0
            for layer_output, gate in zip(encoded, self.gates):
                c, _ = self.cross_attention(s, layer_output, layer_output, key_padding_mask=region_padding,
                                            need_weights=False)
                mixed = mixed + torch.sigmoid(gate(torch.cat([s, c], -1))) * c
        mixed = mixed / math.sqrt(len(encoded))
        return self.feedforward(self.norm_cross(s + self.dropout(mixed)))

    def forward(self, y: Tensor, causal: Tensor, word_padding: Tensor, encoded: list[Tensor],
                region_padding: Tensor, memory: ProjectedMemory | None = None) -> Tensor:
        """``memory``: :meth:`project_memory` of ``encoded``, for decoding (evaluation mode only)."""
        attended, _ = self.self_attention(y, y, y, attn_mask=causal, key_padding_mask=word_padding,
                                          need_weights=False)
        return self._mesh(self.norm_self(y + self.dropout(attended)), encoded, region_padding, memory)

    def step(self, y: Tensor, cache: tuple[Tensor, Tensor] | None, encoded: list[Tensor], region_padding: Tensor,
             memory: ProjectedMemory) -> tuple[Tensor, tuple[Tensor, Tensor]]:
        """One new position (B, 1, d_model), attending to itself and the earlier positions whose self-attention
        keys and values ``cache`` holds; returns its output and the grown cache (evaluation mode only)."""
        attention = self.self_attention
        b, heads = y.shape[0], attention.num_heads
        q, k, v = (x.view(b, 1, heads, -1).transpose(1, 2)
                   for x in F.linear(y, attention.in_proj_weight, attention.in_proj_bias).chunk(3, -1))
        if cache is not None:
            k, v = torch.cat([cache[0], k], 2), torch.cat([cache[1], v], 2)
        out = F.scaled_dot_product_attention(q, k, v)
        s = self.norm_self(y + attention.out_proj(out.transpose(1, 2).reshape(y.shape)))
        return self._mesh(s, encoded, region_padding, memory), (k, v)


def positions(length: int, d: int) -> Tensor:
    """Sinusoidal position encodings (length, d)."""
    position = torch.arange(length, dtype=torch.float32)[:, None]
    rate = torch.exp(torch.arange(0, d, 2, dtype=torch.float32) * (-math.log(10000.0) / d))
    table = torch.zeros(length, d)
    table[:, 0::2], table[:, 1::2] = torch.sin(position * rate), torch.cos(position * rate)
    return table


class Captioner(nn.Module):
    def __init__(self, config: CaptionerConfig):
        super().__init__()
        if len(config.vocabulary) <= len(SPECIAL) or tuple(config.vocabulary[:4]) != SPECIAL:
            raise ValueError("the captioner's vocabulary starts with the special tokens and holds words")
        self.config = config
        c = config
        self.ids = {w: i for i, w in enumerate(c.vocabulary)}
        if c.input_dim <= 0:
            raise ValueError("model.input_dim is unset (training fills it in from the region detector)")
        self.project = nn.Sequential(nn.Linear(c.input_dim, c.d_model), nn.ReLU(inplace=True), nn.Dropout(c.dropout),
                                     nn.LayerNorm(c.d_model))
        self.encoder = nn.ModuleList(EncoderLayer(c) for _ in range(c.layers))
        self.geometry = GeometryBias(c.heads, c.layers) if c.geometry_attention else None
        self.boxes = box_columns(c.input_dim, c.class_features) if c.geometry_attention else None
        self.embed = nn.Embedding(len(c.vocabulary), c.d_model, padding_idx=PAD_ID)
        self.register_buffer("position", positions(c.max_words + 2, c.d_model), persistent=False)
        self.decoder = nn.ModuleList(MeshedDecoderLayer(c) for _ in range(c.layers))
        self.out = nn.Linear(c.d_model, len(c.vocabulary))
        self.half_weights = half_weights_available()  # beam search steps with packed half-precision matrices
        self._half: tuple[tuple, HalfWeightDecoder] | None = None

    def use_half_weights(self, on: bool) -> None:
        """Whether beam search multiplies by packed half-precision copies of the decoder's matrices (the
        default where fbgemm has the product; half_decoding.py) or by the weights themselves. A packed copy is
        kept for when it is switched on again: it is packed anew only when a weight has changed."""
        self.half_weights = on

    def half_decoder(self) -> HalfWeightDecoder | None:
        """The half-precision decoder for a beam search, packed again when a weight has changed; None when
        it is off, the model is training, or its weights are not 32-bit floats on the CPU (fbgemm's product
        is a CPU one)."""
        weight = self.out.weight
        if not self.half_weights or self.training or weight.device.type != "cpu" or weight.dtype != torch.float32:
            return None
        state = weights_state((*self.decoder.parameters(), *self.out.parameters()))
        if self._half is None or self._half[0] != state:
            self._half = (state, HalfWeightDecoder(self))
        return self._half[1]

    # ---- encoding ---------------------------------------------------------------------------------------
    def encode(self, regions: Tensor, padding: Tensor) -> list[Tensor]:
        """Every encoder layer's output for (B, R, input_dim) regions; ``padding`` (B, R) is True where none."""
        x = self.project(regions)
        biases = self.geometry(regions[..., self.boxes]) if self.geometry is not None else [None] * len(self.encoder)
        outputs = []
        for layer, bias in zip(self.encoder, biases):
            x = layer(x, padding, bias)
            outputs.append(x)
        return outputs

    # ---- decoding ---------------------------------------------------------------------------------------
    def token_ids(self, text: str) -> list[int]:
        return [self.ids.get(w, UNK_ID) for w in words(text)][: self.config.max_words]

    def text(self, ids: list[int]) -> str:
        kept = []
        for i in ids:
            if i == EOS_ID:
                break
            if i >= len(SPECIAL):
                kept.append(self.config.vocabulary[i])
        return " ".join(kept)

    def logits(self, tokens: Tensor, encoded: list[Tensor], region_padding: Tensor,
               memory: list[ProjectedMemory] | None = None) -> Tensor:
        """(B, T, vocabulary) next-word logits for (B, T) prefixes starting with the start token;
        ``memory``: :meth:`project_memory` of ``encoded``, which decoding computes once."""
        t = tokens.shape[1]
        y = self.embed(tokens) * math.sqrt(self.config.d_model) + self.position[:t]
        causal = torch.ones(t, t, dtype=torch.bool, device=tokens.device).triu(1)
        word_padding = tokens == PAD_ID
        for i, layer in enumerate(self.decoder):
            y = layer(y, causal, word_padding, encoded, region_padding, None if memory is None else memory[i])
        return self.out(y)

    def project_memory(self, encoded: list[Tensor]) -> list[ProjectedMemory]:
        """Every decoder layer's projection of every encoder layer's output (see the decoder layer's)."""
        return [layer.project_memory(encoded) for layer in self.decoder]

    def step_logits(self, words: Tensor, position: int, caches: list[tuple[Tensor, Tensor] | None],
                    encoded: list[Tensor], region_padding: Tensor, memory: list[ProjectedMemory],
                    half: HalfWeightDecoder | None = None) -> tuple[Tensor, list[tuple[Tensor, Tensor]]]:
        """Incremental decoding: (B, vocabulary) next-word logits after the (B,) ``words`` at ``position``,
        given each decoder layer's self-attention cache of the earlier positions; and the grown caches.
        ``half``: :meth:`half_decoder`, to step with its matrices."""
        y = self.embed(words[:, None]) * math.sqrt(self.config.d_model) + self.position[position]
        if half is not None:
            return half.step_logits(y, caches, region_padding, memory)
        grown = []
        for layer, cache, projected in zip(self.decoder, caches, memory):
            y, cache = layer.step(y, cache, encoded, region_padding, projected)
            grown.append(cache)
        return self.out(y)[:, 0], grown

    def sequence_log_probabilities(self, encoded: list[Tensor], region_padding: Tensor,
                                   sequences: list[list[int]], owners: Tensor) -> tuple[Tensor, Tensor]:
        """(S, T) log-probability of each token of each output sequence (the words, then the end token when
        it has one) given its image's regions, one teacher-forced pass; and the (S, T) mask of real tokens.
        ``owners[i]`` is the image of ``sequences[i]``."""
        length = max(1, max(len(seq) for seq in sequences))
        inputs = torch.full((len(sequences), length), PAD_ID, dtype=torch.long)
        expected = torch.full((len(sequences), length), PAD_ID, dtype=torch.long)
        for row, seq in enumerate(sequences):
            inputs[row, : len(seq)] = torch.tensor([BOS_ID, *seq[:-1]], dtype=torch.long)
            expected[row, : len(seq)] = torch.tensor(seq, dtype=torch.long)
        logits = self.logits(inputs, [e[owners] for e in encoded], region_padding[owners])
        taken = F.log_softmax(logits, -1).gather(2, expected[:, :, None]).squeeze(2)
        real = expected != PAD_ID
        return taken * real, real

    def teacher_forced_loss(self, encoded: list[Tensor], region_padding: Tensor, targets: list[list[int]],
                            owners: Tensor) -> Tensor:
        """Cross entropy per token of each target sentence (then the end token)."""
        taken, real = self.sequence_log_probabilities(encoded, region_padding, [[*t, EOS_ID] for t in targets],
                                                      owners)
        return -taken.sum() / real.sum()

    @torch.no_grad()
    def sample(self, encoded: list[Tensor], region_padding: Tensor, count: int, generator: torch.Generator
               ) -> list[list[int]]:
        """``count`` sentences sampled per image, image by image (B*count of them), each up to and with its
        end token; their log-probabilities come from one teacher-forced pass afterwards, which is far
        cheaper to differentiate than the sampling loop."""
        b = len(region_padding)
        encoded = [e.repeat_interleave(count, 0) for e in encoded]
        padding = region_padding.repeat_interleave(count, 0)
        memory = None if self.training else self.project_memory(encoded)  # dropout needs the module's path
        tokens = torch.full((b * count, 1), BOS_ID, dtype=torch.long)
        done = torch.zeros(b * count, dtype=torch.bool)
        for _ in range(self.config.max_words + 1):
            step = F.softmax(self.logits(tokens, encoded, padding, memory)[:, -1], -1)
            step[:, PAD_ID] = step[:, BOS_ID] = 0.0
            choice = torch.multinomial(step, 1, generator=generator).squeeze(1)
            choice = torch.where(done, torch.full_like(choice, PAD_ID), choice)
            tokens = torch.cat([tokens, choice[:, None]], 1)
            done = done | (choice == EOS_ID)
            if done.all():
                break
        return [[i for i in row[1:].tolist() if i != PAD_ID] for row in tokens]

    @torch.no_grad()
    def beam_search(self, encoded: list[Tensor], region_padding: Tensor, beam_size: int | None = None
                    ) -> list[Caption]:
        """The most probable sentence per image under beam search, with its log-probability."""
        return [beams[0] for beams in self.beam_candidates(encoded, region_padding, beam_size)]

    @torch.no_grad()
    def beam_candidates(self, encoded: list[Tensor], region_padding: Tensor, beam_size: int | None = None,
                        allowed: Tensor | None = None) -> list[list[Caption]]:
        """Every final beam per image, most probable first, each with its log-probability; ``allowed``
        (B, vocabulary), when given, is False for the words an image's sentences may not use."""
        k = beam_size or self.config.beam_size
        b, vocab = len(region_padding), len(self.config.vocabulary)
        # the regions are projected once per image, then each image's k beams read the same keys and values
        memory = [m._replace(keys=m.keys.repeat_interleave(k, 0), values=m.values.repeat_interleave(k, 0))
                  for m in self.project_memory(encoded)]
        encoded = [e.repeat_interleave(k, 0) for e in encoded]
        padding = region_padding.repeat_interleave(k, 0)
        banned = None if allowed is None else ~allowed.repeat_interleave(k, 0)
        half = self.half_decoder()
        caches: list = [None] * len(self.decoder)
        tokens = torch.full((b * k, 1), BOS_ID, dtype=torch.long)
        scores = torch.full((b, k), float("-inf"))
        scores[:, 0] = 0.0  # the k beams start identical: keep one
        done = torch.zeros(b * k, dtype=torch.bool)
        for position in range(self.config.max_words + 1):
            logits, caches = self.step_logits(tokens[:, -1], position, caches, encoded, padding, memory, half)
            step = F.log_softmax(logits, -1)
            step[:, PAD_ID] = step[:, BOS_ID] = float("-inf")
            if banned is not None:
                step = step.masked_fill(banned, float("-inf"))
            finished = torch.full_like(step, float("-inf"))
            finished[:, PAD_ID] = 0.0  # a finished beam only pads, at no cost
            step = torch.where(done[:, None], finished, step)
            total = (scores.reshape(-1, 1) + step).reshape(b, k * vocab)
            scores, flat = total.topk(k, 1)
            beam, word = flat // vocab, flat % vocab
            rows = (torch.arange(b)[:, None] * k + beam).reshape(-1)
            tokens = torch.cat([tokens[rows], word.reshape(-1, 1)], 1)
            caches = [(key[rows], value[rows]) for key, value in caches]
            done = done[rows] | (word.reshape(-1) == EOS_ID)
            if done.all():
                break
        order = scores.argsort(1, descending=True)
        return [[Caption(self.text(tokens[i * k + int(j), 1:].tolist()), float(scores[i, j])) for j in order[i]]
                for i in range(b)]


def pad_regions(inputs: list[Tensor]) -> tuple[Tensor, Tensor]:
    """(B, R, F) regions and (B, R) padding mask from per-image (N_i, F) tensors; an image with no region
    gets one zero region, so that attention always has something to read."""
    width = inputs[0].shape[1]
    count = max(1, max(len(x) for x in inputs))
    batch = torch.zeros(len(inputs), count, width)
    padding = torch.ones(len(inputs), count, dtype=torch.bool)
    for i, x in enumerate(inputs):
        batch[i, : len(x)] = x
        padding[i, : max(1, len(x))] = False
    return batch, padding
