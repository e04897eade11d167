"""Iterative message passing (IMP, Xu et al. 2017) over the detected regions, then an RGCN over its graph.

Every region is a node with a GRU state and every ordered pair an edge with its own GRU state; for a few
rounds nodes read their edges and edges read their two nodes, each message weighted by a learned gate.
Each edge then names its predicate (none, on, under, left, right). torch-geometric's relational graph
convolution reads the graph of confident predicates and scores each node for "can be picked without
disturbing the others"; the best node's box is the one handed to K-GPN.

The edge states start from the pair's two region vectors and their relative geometry, not from a union-box
feature of the image, so that the image is read once, by the detector, for every model.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import Tensor, nn

with warnings.catch_warnings():  # torch-geometric 2.8 scripts a helper at import; torch 2.14 calls that deprecated
    warnings.simplefilter("ignore", FutureWarning)
    from torch_geometric.nn import RGCNConv

from hitlgrasp.models.box_geometry import PAIR_GEOMETRY, relative_geometry
from hitlgrasp.models.scene_graph.config import PREDICATES, SceneGraphConfig


@dataclass
class GraphOutput:
    subjects: Tensor  # (P,) node index of each ordered pair's subject
    objects: Tensor  # (P,) and its object
    predicate_logits: Tensor  # (P, len(PREDICATES))
    graspable_logits: Tensor  # (N,)


def all_pairs(count: int) -> tuple[Tensor, Tensor]:
    """Every ordered pair (i, j), i != j, of ``count`` nodes."""
    i, j = torch.meshgrid(torch.arange(count), torch.arange(count), indexing="ij")
    keep = i != j
    return i[keep], j[keep]


def pair_geometry(boxes: Tensor, subjects: Tensor, objects: Tensor) -> Tensor:
    """(P, 9): how each pair's object lies relative to its subject (:func:`relative_geometry`)."""
    return relative_geometry(boxes[subjects], boxes[objects])


class SceneGraphModel(nn.Module):
    def __init__(self, config: SceneGraphConfig):
        super().__init__()
        if config.input_dim <= 0:
            raise ValueError("model.input_dim is unset (training fills it in from the region detector)")
        self.config = config
        h, d = config.hidden, config.input_dim
        self.node_in = nn.Sequential(nn.Linear(d, h), nn.ReLU(inplace=True))
        self.edge_in = nn.Sequential(nn.Linear(2 * d + PAIR_GEOMETRY, h), nn.ReLU(inplace=True), nn.Linear(h, h),
                                     nn.ReLU(inplace=True))
        self.node_gru, self.edge_gru = nn.GRUCell(h, h), nn.GRUCell(h, h)
        # IMP's gates: how much a node hears an edge it is the subject / object of, and an edge its two nodes
        self.gate_outgoing, self.gate_incoming = nn.Linear(2 * h, 1), nn.Linear(2 * h, 1)
        self.gate_subject, self.gate_object = nn.Linear(2 * h, 1), nn.Linear(2 * h, 1)
        self.predicate = nn.Linear(h, len(PREDICATES))
        sizes = [h] + [config.rgcn_hidden] * config.rgcn_layers
        self.rgcn = nn.ModuleList(RGCNConv(a, b, num_relations=len(PREDICATES) - 1) for a, b in zip(sizes, sizes[1:]))
        self.graspable = nn.Linear(sizes[-1], 1)

    def message_passing(self, x: Tensor, boxes: Tensor) -> tuple[Tensor, Tensor, Tensor, Tensor]:
        """(node states, edge states, subjects, objects) after the configured rounds, for one image."""
        n = len(x)
        subjects, objects = all_pairs(n)
        h = self.node_in(x)
        e = self.edge_in(torch.cat([x[subjects], x[objects], pair_geometry(boxes, subjects, objects)], 1))
        for _ in range(self.config.iterations):
            out_w = torch.sigmoid(self.gate_outgoing(torch.cat([h[subjects], e], 1)))
            in_w = torch.sigmoid(self.gate_incoming(torch.cat([h[objects], e], 1)))
            node_message = (torch.zeros_like(h).index_add(0, subjects, out_w * e)
                            .index_add(0, objects, in_w * e)) / max(1, 2 * (n - 1))
            edge_message = (torch.sigmoid(self.gate_subject(torch.cat([h[subjects], e], 1))) * h[subjects]
                            + torch.sigmoid(self.gate_object(torch.cat([h[objects], e], 1))) * h[objects])
            h, e = self.node_gru(node_message, h), self.edge_gru(edge_message, e)
        return h, e, subjects, objects

    def forward(self, x: Tensor, boxes: Tensor) -> GraphOutput:
        """One image's nodes: (N, input_dim) region inputs and (N, 4) boxes as fractions of the image."""
        h, e, subjects, objects = self.message_passing(x, boxes)
        predicate_logits = self.predicate(e)
        probability, predicate = F.softmax(predicate_logits.detach(), 1).max(1)
        keep = (predicate > 0) & (probability >= self.config.edge_threshold)
        edge_index = torch.stack([subjects[keep], objects[keep]])
        edge_type = predicate[keep] - 1
        y = h
        for i, layer in enumerate(self.rgcn):
            y = layer(y, edge_index, edge_type)
            if i < len(self.rgcn) - 1:
                y = F.relu(y)
        return GraphOutput(subjects, objects, predicate_logits, self.graspable(F.relu(y)).squeeze(1))
