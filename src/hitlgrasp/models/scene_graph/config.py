"""Configuration of the SceneGraph-Rep baseline: IMP (Xu et al. 2017) over detected regions, then an RGCN."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from hitlgrasp.config import RunConfig, Section
from hitlgrasp.engine.settings import TrainSettings

Count = Annotated[int, Field(ge=1)]
Unit = Annotated[float, Field(ge=0, le=1)]

PREDICATES = ("none", "on", "under", "left", "right")


class SceneGraphConfig(Section):
    """Which regions become nodes, the message-passing sizes, and the graspability network."""

    detector: str = "weights/region_detector"  # the region detector whose regions become nodes
    detector_sha256: str = ""  # of the detector weights it was trained on; filled in at training
    input_dim: Annotated[int, Field(ge=0)] = 0  # of one region's input vector; filled in at training
    min_score: Unit = 0.2  # regions scored below this are not nodes
    max_nodes: Count = 20
    hidden: Count = 128  # node and edge GRU states
    iterations: Count = 2  # rounds of message passing
    rgcn_hidden: Count = 64
    rgcn_layers: Count = 2
    edge_threshold: Unit = 0.5  # an edge of the RGCN's graph: its best predicate, when it scores at least this


class SceneGraphTrainSettings(TrainSettings):
    validation_images: Count | None = 200
    graspable_weight: Annotated[float, Field(ge=0)] = 1.0  # of the RGCN's loss against the predicates'
    extra_roots: tuple[str, ...] = ()  # more generated roots, every image of each trained on too


class SceneGraphEvalSettings(Section):
    iou: Annotated[float, Field(gt=0, le=1)] = 0.5
    top_k: Count = 20  # triples kept for predicate recall


class SceneGraphRunConfig(RunConfig):
    model: SceneGraphConfig = SceneGraphConfig()
    train: SceneGraphTrainSettings = SceneGraphTrainSettings()
    eval: SceneGraphEvalSettings = SceneGraphEvalSettings()
