"""The scene-graph baseline as a :class:`~hitlgrasp.engine.trainer.TrainingTask`: predicate cross entropy
over every ordered pair of nodes plus graspability cross entropy over the nodes, trained together."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from hitlgrasp.engine.trainer import TrainingTask
from hitlgrasp.evaluation.scene_graph_eval import ImageGraph, scene_graph_metrics
from hitlgrasp.models.scene_graph.config import PREDICATES, SceneGraphRunConfig
from hitlgrasp.models.scene_graph.model import SceneGraphModel
from hitlgrasp.models.scene_graph.samples import GraphSample


@torch.no_grad()
def predict_graph(model: SceneGraphModel, sample: GraphSample) -> ImageGraph:
    """The model's graph of one image with the truth it is scored against."""
    out = model(sample.inputs, sample.boxes)
    rows = {index: row for row, index in enumerate(sample.true_indices)}
    graph = sample.record.lvmrd.graph
    triples = [(rows[s], p, rows[o]) for s in sample.true_indices for o in sample.true_indices
               for p in PREDICATES[1:] if s != o and graph.holds(s, p, o)]
    names = {o.index: o.name for o in sample.record.scene.objects}
    return ImageGraph(sample.pixel_boxes, sample.labels, sample.scores, out.subjects, out.objects,
                      F.softmax(out.predicate_logits, 1), out.graspable_logits, sample.true_boxes, triples,
                      [names[i] for i in sample.true_indices],
                      {rows[i] for i in sample.record.lvmrd.collision_free if i in rows})


class SceneGraphTask(TrainingTask):
    name = "scenegraph"
    metric = "node_accuracy"

    def __init__(self, config: SceneGraphRunConfig, val_set: list[GraphSample]):
        super().__init__(config)
        self.val_set = val_set

    def build_model(self) -> nn.Module:
        return SceneGraphModel(self.config.model)

    def batch_loss(self, model: nn.Module, batch: list[GraphSample], generator: torch.Generator
                   ) -> dict[str, Tensor]:
        predicate_losses, graspable_losses = [], []
        for sample in batch:
            if not len(sample.inputs):
                continue
            out = model(sample.inputs, sample.boxes)
            if len(out.subjects):
                predicate_losses.append(F.cross_entropy(out.predicate_logits,
                                                        sample.predicates(out.subjects, out.objects)))
            graspable_losses.append(F.binary_cross_entropy_with_logits(out.graspable_logits, sample.graspable))
        zero = sum(p.sum() for p in model.parameters()) * 0.0
        predicates = torch.stack(predicate_losses).mean() if predicate_losses else zero
        graspable = torch.stack(graspable_losses).mean() if graspable_losses else zero
        return {"loss_predicate": predicates, "loss_graspable": self.config.train.graspable_weight * graspable}

    def validate(self, model: nn.Module) -> dict[str, float]:
        if not self.val_set:
            return {}
        limit = self.config.train.validation_images
        samples = self.val_set[:limit] if limit else self.val_set
        net = model.module if hasattr(model, "module") else model
        e = self.config.eval
        metrics = scene_graph_metrics([predict_graph(net, s) for s in samples], e.top_k, e.iou)
        return {k: v for k, v in metrics.items() if k != "images"}
