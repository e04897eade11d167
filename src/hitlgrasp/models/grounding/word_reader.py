"""What a sentence names, read from the text encoder's word (token) vectors rather than its one sentence vector.

The mean-pooled sentence vector mixes every word: "the banana right of the coffee cup" and "the coffee cup
right of the banana" pool to nearly the same vector, so a head on it learns which of two names comes first
in the grammar's few sentence shapes, and other shapes ("can you hand me the ... ?", "the one next to the
..., the ...") read the wrong object as the subject. This reader keeps the words apart: one small
Transformer layer over the frozen encoder's token vectors, then one attention pool each for the subject,
the object and the relation (which words say it). The relation is read by a linear head; the subject and
object classes by ``names``: "learnt", a linear head on the pooled words; "prototypes", how close the
pooled words are, in the pretrained encoder's own space, to each class's training names (the mean word
vector of each name said alone), so that a name training never used ("brolly") can still land on the
class whose names the encoder puts it near; or "both", the sum of the two.
"""

from __future__ import annotations

from typing import Literal

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from hitlgrasp.data.scene_graph import RELATIONS
from hitlgrasp.language.grammar import class_names
from hitlgrasp.language.paraphrase import NAMES
from hitlgrasp.models.grounding.region_choice import SentenceReading
from hitlgrasp.structures.scene import CLASSES

READINGS = 3  # subject, object, relation


def training_names() -> list[tuple[str, ...]]:
    """Per class (in CLASSES order), the names training says it by: the grammar's and the paraphrases'
    (never the held-out set's)."""
    return [(*class_names(c), *NAMES[c]) for c in CLASSES]


@torch.no_grad()
def name_prototypes(encoder: nn.Module) -> Tensor:
    """(C, D): per class, the mean over its training names of ``encoder``'s word vectors of the name said
    alone (the first and last token, [CLS] and [SEP], left out), from the encoder in eval mode."""
    names = training_names()
    flat = [name for per_class in names for name in per_class]
    was_training = encoder.training
    encoder.eval()
    _, tokens, mask = encoder.encode(flat)
    encoder.train(was_training)
    inner = mask.clone()
    inner[:, 0] = False
    inner[torch.arange(len(flat)), mask.sum(1) - 1] = False
    weight = inner.unsqueeze(2).to(tokens)
    vectors = iter((tokens * weight).sum(1) / weight.sum(1).clamp(min=1.0))
    return torch.stack([torch.stack([next(vectors) for _ in per_class]).mean(0) for per_class in names])


PROTOTYPE_SCALE = 10.0  # the cosine's scale, where "prototypes" and "both" start training it


class WordReader(nn.Module):
    """Subject, object and relation of sentences from (N, T, in_dim) token vectors and their (N, T) mask.
    With prototypes among the ``names``, or a ``prototype_weight`` added to learnt names, :meth:`set_prototypes`
    must give each class's training names in the encoder's space before the reader is used."""

    def __init__(self, in_dim: int, dim: int, layers: int, max_tokens: int,
                 names: Literal["learnt", "prototypes", "both"] = "learnt", heads: int = 4, dropout: float = 0.1,
                 prototype_weight: float = 0.0):
        super().__init__()
        self.project = nn.Linear(in_dim, dim)
        self.position = nn.Parameter(torch.zeros(max_tokens, dim))
        nn.init.normal_(self.position, std=0.02)
        layer = nn.TransformerEncoderLayer(dim, heads, 4 * dim, dropout, batch_first=True, norm_first=True)
        self.context = nn.TransformerEncoder(layer, layers, enable_nested_tensor=False) if layers else None
        self.attend = nn.Linear(dim, READINGS)
        learnt, prototypes = names in ("learnt", "both"), names in ("prototypes", "both")
        self.subject = nn.Linear(dim + in_dim, len(CLASSES)) if learnt else None
        self.object = nn.Linear(dim + in_dim, len(CLASSES)) if learnt else None
        self.relation = nn.Linear(dim, len(RELATIONS))
        # computed from the encoder itself (not saved), so that they always match the encoder in use
        self.register_buffer("prototypes", None, persistent=False)
        self.name_scale = nn.Parameter(torch.tensor(PROTOTYPE_SCALE)) if prototypes else None
        self.prototype_weight = 0.0
        self.set_prototype_weight(prototype_weight)

    @property
    def uses_prototypes(self) -> bool:
        return self.name_scale is not None or self.prototype_weight > 0

    def set_prototype_weight(self, weight: float) -> None:
        """The fixed weight of the prototype term added to learnt names (an inference setting: no weight
        changes; the prototypes must be set before it is used)."""
        if weight and self.name_scale is not None:
            raise ValueError("a prototype weight is added to learnt names alone; these names read the prototypes "
                             "already")
        self.prototype_weight = float(weight)

    def set_prototypes(self, prototypes: Tensor) -> None:
        """(C, in_dim) vectors of each class's names."""
        self.prototypes = F.normalize(prototypes.float(), dim=1).to(self.position.device)

    def _logits(self, tokens: Tensor, mask: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        tokens = tokens.float()
        hidden = self.project(tokens) + self.position[: tokens.shape[1]]
        if self.context is not None:
            hidden = self.context(hidden, src_key_padding_mask=~mask)
        weights = self.attend(hidden).masked_fill(~mask[:, :, None], float("-inf")).softmax(1)  # (N, T, 3)
        pooled = torch.einsum("ntk,ntd->nkd", weights, hidden)
        words = torch.einsum("ntk,ntd->nkd", weights, tokens)
        subject, obj = (self._classes(head, pooled[:, k], words[:, k]) for k, head in ((0, self.subject),
                                                                                          (1, self.object)))
        return subject, obj, self.relation(pooled[:, 2])

    def _classes(self, head: nn.Linear | None, pooled: Tensor, words: Tensor) -> Tensor:
        logits = head(torch.cat([pooled, words], 1)) if head is not None else 0.0
        scale = self.name_scale if self.name_scale is not None else PROTOTYPE_SCALE * self.prototype_weight
        if self.uses_prototypes:
            if self.prototypes is None:
                raise RuntimeError("the word reader's name prototypes were never set (set_prototypes)")
            logits = logits + scale * F.normalize(words, dim=1) @ self.prototypes.T
        return logits

    def forward(self, tokens: Tensor, mask: Tensor) -> SentenceReading:
        subject, obj, relation = self._logits(tokens, mask)
        return SentenceReading(subject.softmax(1), obj.softmax(1), relation.softmax(1))

    def loss(self, tokens: Tensor, mask: Tensor, subject: Tensor, obj: Tensor, relation: Tensor,
             word_dropout: float = 0.0) -> Tensor:
        """Cross entropy of the three readings; ``word_dropout`` hides that share of the words (never the
        first token), so that no single word carries a reading alone."""
        if word_dropout:
            hidden = torch.rand(mask.shape, device=mask.device) < word_dropout
            hidden[:, 0] = False
            mask = mask & ~hidden
        logits = self._logits(tokens, mask)
        return sum(F.cross_entropy(out, target, label_smoothing=0.05)
                   for out, target in zip(logits, (subject, obj, relation)))
