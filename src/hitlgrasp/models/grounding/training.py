"""The grounding model as a :class:`~hitlgrasp.engine.trainer.TrainingTask`."""

from __future__ import annotations

import random
from collections.abc import Iterator
from pathlib import Path

import torch
from torch import Tensor, nn
from torchvision import ops

from hitlgrasp.data.grounding_dataset import GroundingDataset, GroundingSample, Query, absent_query, with_absent_queries
from hitlgrasp.data.scene_graph import RELATIONS
from hitlgrasp.engine.checkpoint import load_weights_but
from hitlgrasp.engine.trainer import ParameterGroup, TrainingTask
from hitlgrasp.evaluation.grounding_eval import choose_threshold, ground_outcomes, grounding_metrics
from hitlgrasp.language.paraphrase import paraphrase
from hitlgrasp.models.grounding.config import GroundingRunConfig
from hitlgrasp.models.grounding.model import GroundingModel
from hitlgrasp.models.grounding.region_choice import Evidence, RegionReader, RegionTable, choose_weights, evidence_rows
from hitlgrasp.structures.scene import CLASSES


def subject_fits(queries: list[Query], boxes: dict[int, Tensor], regions: Tensor, own: Tensor,
                 iou: float) -> tuple[Tensor, list[bool]]:
    """Which regions (N, R) and which of the model's own boxes (N) fit each sentence's subject at ``iou``
    (none for a sentence about an absent object)."""
    truth = torch.stack([boxes[q.subject].float() if q.subject is not None else torch.zeros(4) for q in queries])
    present = torch.tensor([q.subject is not None for q in queries])
    region_fit = (ops.box_iou(truth, regions.float()) >= iou) & present[:, None]
    own_fit = (ops.box_iou(truth, own.float()).diagonal() >= iou) & present
    return region_fit, own_fit.tolist()


VALIDATION_QUERIES = {"robot": 6, "human": 4}  # per val image, drawn once, plus one absent sentence per style


def validation_queries(sample: GroundingSample) -> list[Query]:
    """A fixed sample of one image's sentences for validation (the same at every validation)."""
    rng = random.Random(f"val-{sample.image_id}")
    chosen: list[Query] = []
    for style, count in VALIDATION_QUERIES.items():
        mine = [q for q in sample.queries if q.style == style]
        chosen += rng.sample(mine, min(count, len(mine)))
        chosen.append(absent_query(sample.classes, rng, style))
    return chosen


def start_visual_from_detector(model: GroundingModel, name: str) -> None:
    """Copy a region detector's Darknet and feature pyramid into the visual encoder (a resumed run then
    loads its own weights over them). A ConfigError when the two encoders are not built alike."""
    from hitlgrasp.config import ConfigError
    from hitlgrasp.engine.checkpoint_info import CheckpointError
    from hitlgrasp.models.region_detector.cache import load_detector

    try:
        detector, _ = load_detector(name)
    except (OSError, ValueError, CheckpointError) as err:
        raise ConfigError(f"train.visual_init: {err}") from None
    body = detector.shared_encoder
    try:
        model.visual.load_state_dict(body.state_dict())
    except RuntimeError:
        c = detector.config
        raise ConfigError(f"train.visual_init: the region detector's encoder (channels {list(c.channels)}, blocks "
                          f"{list(c.blocks)}, pyramid {c.pyramid}) is not built like model.channels, model.blocks "
                          "and model.pyramid") from None


class GroundingTask(TrainingTask):
    """Every description of every training image (robot and human phrasings, mirrored images with
    "left" and "right" swapped), plus sentences about absent objects that must come out "not found".
    Validation keeps the checkpoint with the best mean of acc@0.5 and absent-rejection, at the
    threshold chosen on those same val sentences (recorded in the checkpoint's eval section)."""

    name = "grounding"
    metric = "val_score"

    def __init__(self, config: GroundingRunConfig, val_set: GroundingDataset | None):
        super().__init__(config)
        self.val_set = val_set
        self._visual_cache: dict[tuple[str, bool], dict[int, Tensor]] = {}
        self._val_tables: list[RegionTable] | None = None

    @property
    def choice_stage(self) -> bool:
        return self.config.train.stage == "region_choice"

    def build_model(self) -> nn.Module:
        model = GroundingModel(self.config.model)
        if self.choice_stage:  # the trained model of train.grounding_from, frozen but for the sentence head
            from hitlgrasp.registry import checkpoint_stem

            stem = checkpoint_stem(Path(self.config.train.grounding_from))
            load_weights_but(model, stem, "sentence_parts", "train.grounding_from")
            for name, parameter in model.named_parameters():
                parameter.requires_grad_(name.startswith("sentence_parts."))
            return model
        if self.config.train.visual_init:
            start_visual_from_detector(model, self.config.train.visual_init)
        return model

    def parameter_groups(self, model: nn.Module) -> list[ParameterGroup]:
        encoder = {id(p) for p in model.encoder_parameters()}
        rest = [p for p in model.parameters() if p.requires_grad and id(p) not in encoder]
        groups = [ParameterGroup("grounding", rest)]
        if encoder:
            groups.append(ParameterGroup("pretrained encoder", model.encoder_parameters(),
                                         self.config.train.encoder_lr_scale))
        return groups

    def batch_loss(self, model: nn.Module, batch: list[GroundingSample],
                   generator: torch.Generator) -> dict[str, Tensor]:
        s = self.config.train
        rng = random.Random(int(torch.randint(2**31 - 1, (1,), generator=generator)))
        if self.choice_stage:
            return self._sentence_parts_loss(getattr(model, "module", model), batch, rng)
        index, texts, boxes = [], [], []
        for n, sample in enumerate(batch):
            for _ in range(s.sentences_per_image):
                if not sample.queries or rng.random() < s.absent_share:
                    query = absent_query(sample.classes, rng, rng.choice(("robot", "human")))
                else:
                    query = rng.choice(sample.queries)
                index.append(n)
                texts.append(query.text)
                boxes.append(None if query.subject is None else sample.boxes[query.subject])
        images = torch.stack([sample.image for sample in batch])
        visual = self._frozen_visual_features(model, batch, images)
        objects = [(n, box, CLASSES.index(sample.names[i])) for n, sample in enumerate(batch)
                   for i, box in sample.boxes.items()]
        maps = [sample.class_map for sample in batch]
        class_maps = torch.stack(maps) if maps and all(m is not None for m in maps) else None
        return model(images, torch.tensor(index), texts, boxes, s.box_loss_weight, objects, s.auxiliary_weight,
                     class_maps, s.class_map_weight, visual)

    def _sentence_parts_loss(self, model: GroundingModel, batch: list[GroundingSample],
                             rng: random.Random) -> dict[str, Tensor]:
        """The sentence head's cross entropy on the scene's own descriptions (their subject's and object's
        classes and relation; a mirrored image's with left and right swapped), a share of them said as a
        training paraphrase instead, from frozen sentence vectors."""
        texts, labels = [], []
        for sample in batch:
            known = [q for q in sample.queries if q.subject is not None and q.object is not None and q.relation]
            for query in rng.sample(known, min(len(known), self.config.train.sentences_per_image)):
                subject, obj = sample.names[query.subject], sample.names[query.object]
                said = paraphrase(subject, query.relation, obj, rng, self.config.train.wide_paraphrases) \
                    if rng.random() < self.config.train.paraphrase_share else query.text
                texts.append(said)
                labels.append((CLASSES.index(subject), CLASSES.index(obj), RELATIONS.index(query.relation)))
        if not texts:
            return {"loss_sentence_parts": next(model.sentence_parts.parameters()).sum() * 0.0}
        model.text_encoder.eval()  # frozen: its vectors are the same at every step, so they are cached
        loss = model.sentence_parts_loss(texts, torch.tensor(labels), self.config.train.word_dropout)
        return {"loss_sentence_parts": loss}

    def _frozen_visual_features(self, model: nn.Module, batch: list[GroundingSample],
                                images: Tensor) -> dict[int, Tensor] | None:
        """A frozen visual encoder's output, computed once per training image (and mirror) and kept in half
        precision (about 50 kB an image at 320x240), so that later epochs train the rest at a fraction of
        the cost; None when the encoder trains."""
        if not self.config.model.freeze_visual:
            return None
        keys = [(sample.image_id, sample.mirrored) for sample in batch]
        missing = [n for n, key in enumerate(keys) if key not in self._visual_cache]
        if missing:
            inner = getattr(model, "module", model)  # under DistributedDataParallel
            with torch.no_grad():
                feats = inner.visual_features(images[missing])
            for row, n in enumerate(missing):
                self._visual_cache[keys[n]] = {s: feats[s][row].half() for s in inner.strides}
        return {s: torch.stack([self._visual_cache[key][s] for key in keys]).float()
                for s in self._visual_cache[keys[0]]}

    def _validation_count(self) -> int:
        limit = self.config.train.validation_images
        return len(self.val_set) if limit is None else min(limit, len(self.val_set))

    def _validation_items(self) -> Iterator[tuple[Tensor, dict[int, Tensor], list[Query], None]]:
        for i in range(self._validation_count()):
            sample = self.val_set[i]
            yield sample.image, sample.boxes, validation_queries(sample), None

    def validate(self, model: nn.Module) -> dict[str, float]:
        if self.val_set is None or len(self.val_set) == 0:
            return {}
        if self.choice_stage:
            return self._choose_region_weights(getattr(model, "module", model))
        outcomes = ground_outcomes(model, self._validation_items(), self.config.eval.batch_size,
                                   self.config.eval.iou)
        threshold = choose_threshold(outcomes)
        m = grounding_metrics(outcomes, threshold)
        self.config = self.config.model_copy(
            update={"eval": self.config.eval.model_copy(update={"threshold": threshold})})
        return {"val_score": (m["acc@0.5"] + m["rejected_absent"]) / 2, "acc@0.5": m["acc@0.5"],
                "rejected_absent": m["rejected_absent"], "rejected_present": m["rejected_present"],
                "threshold": threshold}

    @torch.no_grad()
    def _choose_region_weights(self, model: GroundingModel) -> dict[str, float]:
        """The region choice's weights and threshold, chosen on every sentence of the val images (and one
        absent-object sentence per phrasing, as ``hitlgrasp eval grounding`` grounds them): the 5% rule on
        true sentences then holds where it is measured. Recorded in the config that the checkpoint keeps."""
        choice = self.config.model.region_choice
        model.eval()
        if self._val_tables is None:  # the detector's regions of the val images do not change: detect once
            reader = RegionReader.load(choice)
            self._val_tables = [reader.table(self.val_set[i].image) for i in range(self._validation_count())]
        items: list[Evidence] = []
        for i, table in enumerate(self._val_tables):
            sample = self.val_set[i]
            queries = with_absent_queries(sample)
            texts = model.sentences_as_read([q.text for q in queries])  # as the model reads them at inference
            features = model.image_features(sample.image[None])
            probs, deltas, grid, own = model.own_answer(features, torch.zeros(len(texts), dtype=torch.long), texts)
            scores = model.region_evidence(probs, deltas, grid, texts, table)
            region_correct, own_correct = subject_fits(queries, sample.boxes, table.boxes, own, self.config.eval.iou)
            items += evidence_rows(scores, region_correct, own_correct, probs[:, -1],
                                   [q.subject is not None for q in queries], [q.style for q in queries], i)
        chosen = choose_weights(items, choice.min_mass)
        update = {k: chosen[k] for k in ("subject_weight", "pair_weight", "found_weight", "threshold")}
        model_config = self.config.model.model_copy(update={"region_choice": choice.model_copy(update=update)})
        self.config = self.config.model_copy(update={"model": model_config})
        return {"val_score": (chosen["acc@0.5"] + chosen["rejected_absent"]) / 2} | chosen
