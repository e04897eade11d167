"""One-stage visual grounding (paper Section 3.3, after Yang et al. 2019): a sentence to one box, or none.

Visual features at three strides, a sentence vector from the text encoder, and the 8-channel
coordinate map are fused per cell; a YOLOv3-style head scores 3 anchors per cell. One softmax runs
over every anchor of every scale plus one "not in the scene" logit, so that a sentence about an
absent object can say so. The image's share of the first fusion layer is computed once per image
(:meth:`GroundingModel.image_features`), so a person's correction re-grounds without the image encoder.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from hitlgrasp.language.name_neighbours import NameNeighbours, unit_vectors
from hitlgrasp.language.spelling import SpellingCorrector, training_words
from hitlgrasp.language.text_encoders import BertSentenceEncoder, TransformerSentenceEncoder
from hitlgrasp.language.wordnet_names import NameMapper
from hitlgrasp.language.words import Vocabulary
from hitlgrasp.models.darknet import Residual, build_visual, conv_bn, cut_to_input
from hitlgrasp.models.dense_classes import dense_class_heads, dense_class_loss
from hitlgrasp.models.fast_inference import FastInference
from hitlgrasp.models.few_threads import few_threads
from hitlgrasp.models.grounding.config import GroundingConfig
from hitlgrasp.models.grounding.region_choice import (
    RegionScores,
    RegionTable,
    SentenceParts,
    SentenceReading,
    found_score,
    region_scores,
    voted_with_own,
)
from hitlgrasp.models.grounding.word_reader import WordReader, name_prototypes, training_names
from hitlgrasp.structures.scene import CLASSES

IMAGE_MEAN = (0.485, 0.456, 0.406)
IMAGE_STD = (0.229, 0.224, 0.225)
COORD_CHANNELS = 8
TEXT_CACHE = 200_000  # sentences whose frozen-encoder vector is kept (384 floats each for MiniLM)
WORDS_CACHE = 50_000  # of those, how many also keep their word vectors (for a word reader; about 20 kB each)


@dataclass(frozen=True)
class GroundingResult:
    """``box`` (x1, y1, x2, y2) in input pixels; ``score`` = 1 - p(not in the scene); ``found`` = score at or
    above the threshold."""

    box: tuple[float, float, float, float]
    score: float
    found: bool


def coordinate_map(height: int, width: int, device: torch.device) -> Tensor:
    """(8, H, W): each cell's xmin, ymin, xmax, ymax, x centre, y centre in [-1, 1], then 1/H and 1/W."""
    ys = torch.arange(height, device=device, dtype=torch.float32)
    xs = torch.arange(width, device=device, dtype=torch.float32)
    gy, gx = torch.meshgrid(ys, xs, indexing="ij")
    return torch.stack([gx / width * 2 - 1, gy / height * 2 - 1, (gx + 1) / width * 2 - 1, (gy + 1) / height * 2 - 1,
                        (gx + 0.5) / width * 2 - 1, (gy + 0.5) / height * 2 - 1,
                        torch.full_like(gx, 1 / height), torch.full_like(gx, 1 / width)])


def shape_iou(wh: Tensor, anchors: Tensor) -> Tensor:
    """IoU of a (w, h) with each anchor's (w, h), both centred at one point."""
    inter = torch.minimum(wh[0], anchors[:, 0]) * torch.minimum(wh[1], anchors[:, 1])
    return inter / (wh[0] * wh[1] + anchors[:, 0] * anchors[:, 1] - inter)


def check_prototypes(config: GroundingConfig) -> None:
    """Class-name prototypes live in the pretrained encoder's own space: ValueError for any other encoder."""
    choice = config.region_choice
    if (choice.names != "learnt" or choice.prototype_weight) and (
            config.encoder != "bert" or config.bert_trainable_layers):
        raise ValueError(f"model.region_choice.names {choice.names} (prototype_weight {choice.prototype_weight}) "
                         "needs the frozen pretrained encoder (model.encoder bert, model.bert_trainable_layers 0)")


def build_text_encoder(config: GroundingConfig) -> nn.Module:
    if config.encoder == "bert":
        return BertSentenceEncoder(config.bert_path, config.bert_pooling, max_tokens=config.max_tokens)
    if not config.vocabulary:
        raise ValueError("the transformer encoder needs model.vocabulary (built from the training text)")
    return TransformerSentenceEncoder(Vocabulary(list(config.vocabulary)), config.transformer_dim,
                                      config.transformer_layers, config.transformer_heads,
                                      config.transformer_feedforward, config.max_tokens)


class GroundingModel(nn.Module):
    def __init__(self, config: GroundingConfig):
        super().__init__()
        if len(config.anchors) % len(config.strides):
            raise ValueError(f"{len(config.anchors)} anchors cannot be shared by {len(config.strides)} strides")
        self.config = config
        self.strides = tuple(sorted(config.strides))
        self.per_cell = len(config.anchors) // len(self.strides)
        e, f = config.embed_dim, config.fusion_dim
        self.visual = build_visual(config.visual, config.channels, config.blocks, config.pyramid)
        self._visual = FastInference(self.visual)  # folded and channels-last where no gradient reaches it
        self.text_encoder = build_text_encoder(config)
        # asked of every sentence: walking BERT's modules each time cost more than the grounding head
        self._text_parameters = list(self.text_encoder.parameters())
        self.text_proj = nn.Sequential(nn.Linear(self.text_encoder.out_dim, e), nn.ReLU(inplace=True), nn.Linear(e, e))
        keys = [str(s) for s in self.strides]
        self.adapter = nn.ModuleDict({k: nn.Sequential(*[Residual(self.visual.out_channels[int(k)])
                                                         for _ in range(config.visual_adapter_blocks)])
                                      for k in keys})
        self._adapter = {k: FastInference(block) for k, block in self.adapter.items()}  # as self._visual
        self.visual_proj = nn.ModuleDict({k: nn.Conv2d(self.visual.out_channels[int(k)], e, 1) for k in keys})
        # the first fusion layer, a 1x1 conv over [visual | text | coordinates], split into its image part
        # (once per image) and its text part (once per sentence)
        self.fuse_image = nn.ModuleDict({k: nn.Conv2d(e + COORD_CHANNELS, f, 1) for k in keys})
        self.fuse_text = nn.ModuleDict({k: nn.Linear(e, f, bias=False) for k in keys})
        # and a multiplicative term, the image part scaled per channel by the sentence (1 + gate(text)): an
        # additive fusion alone leaves "does this cell look like what the sentence names" to one ReLU layer
        self.fuse_gate = nn.ModuleDict({k: nn.Linear(e, f) for k in keys}) if config.multiplicative_fusion else None
        self.trunk = nn.ModuleDict({k: nn.Sequential(nn.BatchNorm2d(f), nn.ReLU(inplace=True), conv_bn(f, f, 3),
                                                     conv_bn(f, f, 1)) for k in keys})
        self.head = nn.ModuleDict({k: nn.Conv2d(f, self.per_cell * 5, 1) for k in keys})
        self.absent = nn.Sequential(nn.Linear(f * len(keys), f), nn.ReLU(inplace=True), nn.Linear(f, 1))
        # training only: from the image's features alone, where every object is and what it is, so that the
        # encoder learns objects from all of an image's boxes at once, not just from the one a sentence names
        self.objectness = nn.ModuleDict({k: nn.Conv2d(f, self.per_cell, 1) for k in keys})
        self.classify = nn.Linear(f, len(CLASSES))
        # training only: every cell's class (or none) from the visual features, taught by segmentation maps
        self.dense_classes = dense_class_heads({int(k): self.visual.out_channels[int(k)] for k in keys}
                                               ) if config.dense_class_head else None
        # reads a sentence's classes and relation, to choose among the region detector's regions (region_choice.py)
        self.sentence_parts = self._sentence_reader(config)
        self.register_buffer("anchors", torch.tensor(config.anchors, dtype=torch.float32), persistent=False)
        self.register_buffer("mean", torch.tensor(IMAGE_MEAN).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("std", torch.tensor(IMAGE_STD).view(1, 3, 1, 1), persistent=False)
        self._freeze_text_encoder(config)
        if config.freeze_visual:
            self.visual.requires_grad_(False)
        self._text_cache: OrderedDict[str, Tensor] = OrderedDict()
        self._words_cache: OrderedDict[str, tuple[Tensor, Tensor]] = OrderedDict()
        self._grids: dict[tuple, Tensor] = {}
        self._speller: SpellingCorrector | None = None
        self._names: NameMapper | None = None
        self._neighbours: NameNeighbours | None = None
        if self.reads_words and self.sentence_parts.uses_prototypes:
            self.sentence_parts.set_prototypes(name_prototypes(self.text_encoder))

    def _sentence_reader(self, config: GroundingConfig) -> nn.Module | None:
        choice = config.region_choice
        if choice is None:
            return None
        if choice.reader == "sentence":
            return SentenceParts(self.text_encoder.out_dim, choice.hidden)
        check_prototypes(config)
        return WordReader(self.text_encoder.out_dim, choice.reader_dim, choice.reader_layers, config.max_tokens,
                          choice.names, prototype_weight=choice.prototype_weight)

    def set_prototype_weight(self, weight: float) -> None:
        """Change the word reader's ``prototype_weight`` (an inference setting) on a built model, as a choice
        on val does; the config follows."""
        if not self.reads_words:
            raise ValueError("a prototype weight needs the word reader (model.region_choice.reader words)")
        choice = self.config.region_choice.model_copy(update={"prototype_weight": float(weight)})
        config = self.config.model_copy(update={"region_choice": choice})
        check_prototypes(config)
        self.sentence_parts.set_prototype_weight(weight)
        if self.sentence_parts.uses_prototypes and self.sentence_parts.prototypes is None:
            self.sentence_parts.set_prototypes(name_prototypes(self.text_encoder))
        self.config = config

    # --- text -----------------------------------------------------------------------------------------
    def _freeze_text_encoder(self, config: GroundingConfig) -> None:
        """BERT is frozen but for its top ``bert_trainable_layers`` layers; the transformer trains whole."""
        if config.encoder != "bert":
            return
        bert = self.text_encoder.bert
        for p in bert.parameters():
            p.requires_grad_(False)
        layers = bert.encoder.layer
        for layer in layers[len(layers) - min(config.bert_trainable_layers, len(layers)):]:
            for p in layer.parameters():
                p.requires_grad_(True)

    @property
    def text_frozen(self) -> bool:
        return not any(p.requires_grad for p in self._text_parameters)

    def train(self, mode: bool = True) -> GroundingModel:
        super().train(mode)
        if self.text_frozen:
            self.text_encoder.eval()  # a frozen encoder keeps its dropout off, so its vectors can be cached
        if self.config.freeze_visual:
            self.visual.eval()  # and a frozen visual encoder keeps its batch-norm statistics
        return self

    def encoder_parameters(self) -> list[nn.Parameter]:
        """The pretrained encoder's trainable parameters (empty when frozen or not pretrained)."""
        if self.config.encoder != "bert":
            return []
        return [p for p in self.text_encoder.parameters() if p.requires_grad]

    def external_keys(self) -> set[str]:
        """State that comes from the pretrained encoder's own folder, not from our checkpoints."""
        if self.config.encoder != "bert":
            return set()
        frozen = {name for name, p in self.text_encoder.named_parameters() if not p.requires_grad}
        buffers = {name for name, _ in self.text_encoder.named_buffers()}
        return {f"text_encoder.{name}" for name in frozen | buffers}

    def checkpoint_state(self) -> dict[str, Tensor]:
        external = self.external_keys()
        return {k: v for k, v in self.state_dict().items() if k not in external}

    @property
    def reads_words(self) -> bool:
        return isinstance(self.sentence_parts, WordReader)

    def clear_text_cache(self) -> None:
        """Forget every cached sentence (a benchmark that times the text encoder wants this)."""
        self._text_cache.clear()
        self._words_cache.clear()

    def _encode_frozen(self, texts: list[str]) -> None:
        """Run the frozen text encoder once on the texts the caches lack: the sentence vector always, the word
        vectors too where the sentence head reads them (one pass gives both)."""
        words = self.reads_words
        missing = [t for t in dict.fromkeys(texts)
                   if t not in self._text_cache or (words and t not in self._words_cache)]
        if not missing:
            return
        with torch.no_grad():
            pooled, tokens, mask = self.text_encoder.encode(missing)
        for text, vector, row, valid in zip(missing, pooled, tokens, mask):
            self._text_cache[text] = vector
            if words:
                length = int(valid.sum())
                self._words_cache[text] = (row[:length].clone(), valid[:length].clone())

    @staticmethod
    def _touch(cache: OrderedDict, texts: list[str], limit: int) -> None:
        for text in texts:  # least recently used first out, and never a sentence of this batch
            cache.move_to_end(text)
        while len(cache) > limit:
            cache.popitem(last=False)

    def sentence_vectors(self, texts: list[str]) -> Tensor:
        if not self.text_frozen:
            return self.text_encoder(texts)
        self._encode_frozen(texts)
        vectors = torch.stack([self._text_cache[t] for t in texts])
        self._touch(self._text_cache, texts, TEXT_CACHE)
        return vectors

    def word_vectors(self, texts: list[str]) -> tuple[Tensor, Tensor]:
        """(N, T, D) token vectors of the text encoder's last layer and their (N, T) mask; a frozen encoder's
        are cached with the sentence vector, each sentence's own length kept."""
        if not self.text_frozen:
            return self.text_encoder.encode(texts)[1:]
        self._encode_frozen(texts)
        cache = self._words_cache
        length = max(len(cache[t][0]) for t in texts)
        tokens = torch.zeros(len(texts), length, cache[texts[0]][0].shape[1])
        mask = torch.zeros(len(texts), length, dtype=torch.bool)
        for row, text in enumerate(texts):
            vectors, valid = cache[text]
            tokens[row, : len(vectors)], mask[row, : len(valid)] = vectors, valid
        self._touch(cache, texts, WORDS_CACHE)
        return tokens, mask

    def read_sentences(self, texts: list[str]) -> SentenceReading:
        """The sentence head's subject, object and relation of each sentence."""
        if self.sentence_parts is None:
            raise ValueError("this grounding model has no region choice (model.region_choice)")
        if self.reads_words:
            return self.sentence_parts(*self.word_vectors(texts))
        return self.sentence_parts(self.sentence_vectors(texts))

    def sentence_parts_loss(self, texts: list[str], labels: Tensor, word_dropout: float = 0.0) -> Tensor:
        """The sentence head's cross entropy; ``labels`` (N, 3): subject class, object class, relation id."""
        if self.reads_words:
            return self.sentence_parts.loss(*self.word_vectors(texts), *labels.T, word_dropout=word_dropout)
        return self.sentence_parts.loss(self.sentence_vectors(texts), *labels.T)

    def encode_texts(self, texts: list[str]) -> Tensor:
        """(N, embed_dim) L2-normalised sentence vectors."""
        vectors = F.dropout(self.sentence_vectors(texts), self.config.text_dropout, self.training)
        return F.normalize(self.text_proj(vectors), dim=1)

    # --- image ----------------------------------------------------------------------------------------
    def visual_features(self, images: Tensor) -> dict[int, Tensor]:
        """The visual encoder's output per stride, for (B, 3, H, W) images in [0, 1]."""
        return self._visual((images - self.mean) / self.std)

    def image_features(self, images: Tensor) -> dict[int, Tensor]:
        """Per stride, the image's share of the first fusion layer: (B, fusion_dim, H, W)."""
        return self._fusion_inputs(self.visual_features(images))

    def features_from_pyramid(self, pyramid: dict[int, Tensor], height: int, width: int) -> dict[int, Tensor]:
        """:meth:`image_features` from a feature pyramid that an identical encoder computed on the image padded
        below and right (the region detector's, :meth:`RegionDetector.detect_with_pyramid`): each stride's
        map cut to the cells that a ``height`` x ``width`` input gives."""
        return self._fusion_inputs(cut_to_input(pyramid, self.strides, height, width))

    def shares_encoder_with(self, encoder: nn.Module) -> bool:
        """Whether ``encoder`` (a region detector's Darknet and pyramid) holds this model's frozen visual
        weights exactly, so that its pyramid may stand in for this model's own."""
        if not self.config.freeze_visual:
            return False
        own, other = self.visual.state_dict(), encoder.state_dict()
        return own.keys() == other.keys() and all(
            own[k].shape == other[k].shape and torch.equal(own[k].to(other[k].dtype), other[k]) for k in own)

    def _fusion_inputs(self, feats: dict[int, Tensor]) -> dict[int, Tensor]:
        out = {}
        for s in self.strides:
            v = F.normalize(self.visual_proj[str(s)](self._adapter[str(s)](feats[s])), dim=1)
            coord = coordinate_map(v.shape[2], v.shape[3], v.device).expand(len(v), -1, -1, -1)
            out[s] = self.fuse_image[str(s)](torch.cat([v, coord], dim=1))
        return out

    def _anchor_grid(self, features: dict[int, Tensor]) -> Tensor:
        """(T, 5) per anchor: cell column, cell row, stride, anchor width, anchor height, in score order."""
        key = tuple((s, *features[s].shape[2:]) for s in self.strides)
        if key not in self._grids:
            rows = []
            for n, (s, h, w) in enumerate(key):
                anchors = self.anchors[n * self.per_cell:(n + 1) * self.per_cell].cpu()
                gy, gx = torch.meshgrid(torch.arange(h), torch.arange(w), indexing="ij")
                cells = torch.stack([gx.reshape(-1), gy.reshape(-1)], 1).float()
                cells = cells.repeat_interleave(self.per_cell, 0)
                sizes = anchors.repeat(h * w, 1)
                rows.append(torch.cat([cells, torch.full((len(cells), 1), float(s)), sizes], 1))
            self._grids[key] = torch.cat(rows)
        return self._grids[key].to(self.anchors.device)

    def score(self, features: dict[int, Tensor], image_index: Tensor, text: Tensor) -> tuple[Tensor, Tensor]:
        """(logits (N, T + 1), the last one "not in the scene"; box terms (N, T, 4)) for N sentences, each
        about the image ``image_index[n]`` of ``features``."""
        logits, deltas, pooled = [], [], []
        for s in self.strides:
            k = str(s)
            image_part = features[s][image_index]
            x = image_part + self.fuse_text[k](text)[:, :, None, None]
            if self.fuse_gate is not None:
                x = x + image_part * self.fuse_gate[k](text)[:, :, None, None]
            x = self.trunk[k](x)
            pooled.append(x.amax(dim=(2, 3)))
            out = self.head[k](x)
            n, _, h, w = out.shape
            out = out.view(n, self.per_cell, 5, h, w).permute(0, 3, 4, 1, 2).reshape(n, h * w * self.per_cell, 5)
            logits.append(out[..., 4])
            deltas.append(out[..., :4])
        logits.append(self.absent(torch.cat(pooled, 1)))
        return torch.cat(logits, 1), torch.cat(deltas, 1)

    # --- training -------------------------------------------------------------------------------------
    def targets(self, grid: Tensor, boxes: list[Tensor | None]) -> tuple[Tensor, Tensor, Tensor]:
        """(index per sentence: its positive anchor, or T for "not in the scene"; which have a box; box
        terms to regress (N, 4): sigmoid offsets in the cell and log size ratios)."""
        total = len(grid)
        index = torch.full((len(boxes),), total, dtype=torch.long)
        terms = torch.zeros(len(boxes), 4)
        for n, box in enumerate(boxes):
            if box is None:
                continue
            x1, y1, x2, y2 = box.tolist()
            w, h, cx, cy = max(x2 - x1, 1.0), max(y2 - y1, 1.0), (x1 + x2) / 2, (y1 + y2) / 2
            best = int(shape_iou(torch.tensor([w, h]), self.anchors.cpu()).argmax())
            level, local = divmod(best, self.per_cell)
            stride = self.strides[level]
            candidates = (grid[:, 2] == stride).nonzero().squeeze(1)
            cols, rows = int(grid[candidates, 0].max()) + 1, int(grid[candidates, 1].max()) + 1
            j, i = min(int(cx // stride), cols - 1), min(int(cy // stride), rows - 1)
            index[n] = int(candidates[0]) + (i * cols + j) * self.per_cell + local
            aw, ah = self.anchors[best].tolist()
            terms[n] = torch.tensor([cx / stride - j, cy / stride - i, math.log(w / aw), math.log(h / ah)])
        return index.to(grid.device), index < total, terms.to(grid.device)

    def auxiliary_losses(self, features: dict[int, Tensor], grid: Tensor, objects: list[tuple[int, Tensor, int]],
                         weight: float) -> dict[str, Tensor]:
        """Objectness (binary cross entropy, positive at each object's anchor, positives and negatives averaged
        apart) and each object's class at its anchor, from the image features alone; ``objects``: (image, box,
        class id)."""
        flat, logits = [], []
        for s in self.strides:
            x = F.relu(features[s])
            n, f, h, w = x.shape
            flat.append(x.permute(0, 2, 3, 1).reshape(n, h * w, f).repeat_interleave(self.per_cell, 1))
            logits.append(self.objectness[str(s)](x).permute(0, 2, 3, 1).reshape(n, h * w * self.per_cell))
        flat_features, objectness = torch.cat(flat, 1), torch.cat(logits, 1)
        index, _, _ = self.targets(grid, [box for _, box, _ in objects])
        images = torch.tensor([i for i, _, _ in objects], dtype=torch.long, device=grid.device)
        target = torch.zeros_like(objectness)
        target[images, index] = 1.0
        classes = torch.tensor([c for _, _, c in objects], dtype=torch.long, device=grid.device)
        each = F.binary_cross_entropy_with_logits(objectness, target, reduction="none")
        found = each[target > 0].mean() + each[target == 0].mean()  # positives and negatives weigh alike
        named = F.cross_entropy(self.classify(flat_features[images, index]), classes)
        return {"loss_objectness": weight * found, "loss_object_class": weight * named}

    def forward(self, images: Tensor, image_index: Tensor, texts: list[str], boxes: list[Tensor | None],
                box_weight: float = 5.0, objects: list[tuple[int, Tensor, int]] | None = None,
                auxiliary_weight: float = 0.0, class_maps: Tensor | None = None,
                class_map_weight: float = 0.0, visual_features: dict[int, Tensor] | None = None) -> dict[str, Tensor]:
        """Training losses: cross entropy over every anchor and "not in the scene", and box terms (MSE,
        weighted) at the positive anchor; with ``objects`` and a weight, the auxiliary losses too; with
        ``class_maps`` and the dense class head, the dense class loss. ``visual_features``: the visual
        encoder's output for ``images`` already computed (a frozen encoder's, kept by the training task)."""
        feats = self.visual_features(images) if visual_features is None else visual_features
        features = self._fusion_inputs(feats)
        logits, deltas = self.score(features, image_index, self.encode_texts(texts))
        grid = self._anchor_grid(features)
        index, has_box, terms = self.targets(grid, boxes)
        losses = {"loss_confidence": F.cross_entropy(logits, index)}
        if objects and auxiliary_weight:
            losses.update(self.auxiliary_losses(features, grid, objects, auxiliary_weight))
        if class_maps is not None and class_map_weight and self.dense_classes is not None:
            losses["loss_dense_class"] = class_map_weight * dense_class_loss(self.dense_classes, feats, class_maps)
        if has_box.any():
            chosen = deltas[has_box.nonzero().squeeze(1), index[has_box]]
            predicted = torch.cat([torch.sigmoid(chosen[:, :2]), chosen[:, 2:]], 1)
            losses["loss_box"] = box_weight * F.mse_loss(predicted, terms[has_box], reduction="sum") / len(boxes)
        else:
            losses["loss_box"] = deltas.sum() * 0.0
        return losses

    # --- inference ------------------------------------------------------------------------------------
    def sentences_as_read(self, texts: list[str]) -> list[str]:
        """The sentences as the model reads them: with ``model.spelling``, one-letter typos mended against the
        training text's words and the text encoder's vocabulary; with ``model.wordnet_names``, other names of
        a class read as the class's name; with ``model.name_heads``, unknown words before a class's name
        dropped; otherwise as given."""
        if self.config.spelling:
            if self._speller is None:
                self._speller = SpellingCorrector(training_words(), self.text_encoder.whole_words())
            texts = [self._speller(text) for text in texts]
        if self.config.wordnet_names or self.config.name_heads:
            if self._names is None:
                self._names = NameMapper(training_words(), None if self.config.wordnet_names else {},
                                         heads=self.config.name_heads)
            texts = [self._names(text) for text in texts]
        if self.config.name_neighbours is not None:
            if self._neighbours is None:
                self._neighbours = self._name_neighbours()
            texts = [self._neighbours(text) for text in texts]
        return texts

    def _name_neighbours(self) -> NameNeighbours:
        """MiniLM's sentence vectors (mean-pooled, as it was trained for likeness) for the nearest names: from
        this model's own text encoder where that is the packaged MiniLM, frozen and mean-pooled; otherwise from
        the packaged MiniLM loaded beside it, outside the state dict."""
        config = self.config
        own = (config.encoder == "bert" and config.bert_path is None and config.bert_pooling == "mean"
               and self.text_frozen)
        encoder = self.text_encoder if own else BertSentenceEncoder(None, "mean", max_tokens=config.max_tokens).eval()
        names = {name: cls for cls, per_class in zip(CLASSES, training_names()) for name in per_class}
        settings = config.name_neighbours
        return NameNeighbours(unit_vectors(lambda texts: encoder.encode(texts)[0]), training_words(), names,
                              settings.threshold, settings.margin, settings.bare_names)

    @torch.no_grad()
    def ground_features(self, features: dict[int, Tensor], image_index: Tensor, texts: list[str],
                        threshold: float = 0.5, regions: list[RegionTable] | None = None) -> list[GroundingResult]:
        """One result per sentence, from image features already computed (a correction costs only this).
        With ``regions`` (per image of ``features``, in the model's input pixels) and a model that has a
        region choice, the box is chosen among the regions and ``threshold`` applies to the found score of
        region_choice.py (``model.region_choice.threshold`` is the one chosen on val)."""
        texts = self.sentences_as_read(texts)
        probs, deltas, grid, boxes = self.own_answer(features, image_index, texts)
        scores = 1.0 - probs[:, -1]
        choice = self.config.region_choice
        if regions is not None and choice is not None and self.sentence_parts is not None:
            for image in image_index.unique().tolist():
                rows = (image_index == image).nonzero().squeeze(1)
                evidence = self.region_evidence(probs[rows], deltas[rows], grid, [texts[n] for n in rows.tolist()],
                                                regions[image])
                scores[rows] = found_score(probs[rows, -1], evidence, choice.found_weight)
                if evidence.mass.shape[1] == 0:
                    continue
                pick, trusted = evidence.choose(choice.subject_weight, choice.pair_weight, choice.min_mass)
                chosen = voted_with_own(regions[image].boxes.to(boxes)[pick], boxes[rows], choice.own_box_weight,
                                     choice.own_box_iou)
                boxes[rows] = torch.where(trusted[:, None], chosen, boxes[rows])
        return [GroundingResult(tuple(box), score, score >= threshold)
                for box, score in zip(boxes.tolist(), scores.tolist())]

    def own_answer(self, features: dict[int, Tensor], image_index: Tensor, texts: list[str]
                   ) -> tuple[Tensor, Tensor, Tensor, Tensor]:
        """The one-stage model's answer: the softmax over anchors and "not in the scene" (N, T + 1), the box
        terms (N, T, 4), the anchor grid (T, 5), and each sentence's best anchor's box (N, 4)."""
        logits, deltas = self.score(features, image_index, self.encode_texts(texts))
        probs = logits.softmax(1)
        grid = self._anchor_grid(features)
        best = probs[:, :-1].argmax(1)
        return probs, deltas, grid, self.decode(grid[best], deltas[torch.arange(len(texts)), best])

    def region_evidence(self, probs: Tensor, deltas: Tensor, grid: Tensor, texts: list[str],
                        table: RegionTable) -> RegionScores:
        """The factors of region_choice.py for sentences about one image, from :meth:`own_answer`."""
        reading = self.read_sentences(texts)
        anchor_boxes = torch.stack([self.decode(grid, d) for d in deltas])
        return region_scores(probs[:, :-1], anchor_boxes, reading, RegionTable(table.boxes.to(probs),
                                                                                table.classes.to(probs)))

    def decode(self, anchors: Tensor, deltas: Tensor) -> Tensor:
        """(N, 4) boxes from anchor rows of :meth:`_anchor_grid` and their box terms, clipped to the image."""
        stride = anchors[:, 2]
        cx = (anchors[:, 0] + deltas[:, 0].sigmoid()) * stride
        cy = (anchors[:, 1] + deltas[:, 1].sigmoid()) * stride
        w = anchors[:, 3] * deltas[:, 2].clamp(max=4).exp()
        h = anchors[:, 4] * deltas[:, 3].clamp(max=4).exp()
        boxes = torch.stack([cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2], 1)
        limits = boxes.new_tensor([self.config.width, self.config.height] * 2)
        return torch.minimum(boxes.clamp(min=0), limits)

    @torch.no_grad()
    def ground_sentence(self, features: dict[int, Tensor], text: str, threshold: float = 0.5,
                        region_table: RegionTable | None = None) -> GroundingResult:
        """One sentence on one image's features (a person's correction, ``hitlgrasp ground``), on one thread:
        a sentence is hundreds of small operations, faster there (models/few_threads.py)."""
        with few_threads():
            return self.ground_features(features, torch.zeros(1, dtype=torch.long), [text], threshold,
                                        None if region_table is None else [region_table])[0]

    def ground(self, images: Tensor, texts: list[str], image_index: Tensor | None = None,
               threshold: float = 0.5, regions: list[RegionTable] | None = None) -> list[GroundingResult]:
        """Ground each sentence in its image (``image_index``; default: sentence n in image n)."""
        if image_index is None:
            image_index = torch.arange(len(texts))
        return self.ground_features(self.image_features(images), image_index.to(images.device), texts, threshold,
                                    regions)
