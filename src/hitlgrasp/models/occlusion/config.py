"""Configuration of the occlusion reader: a small CNN that says, for two overlapping detected regions, which
lies on the other, from the pixels of the pair's union and a mask of each box."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from hitlgrasp.config import RunConfig, Section
from hitlgrasp.engine.settings import TrainSettings

Count = Annotated[int, Field(ge=1)]
Unit = Annotated[float, Field(ge=0, le=1)]

# a pair (a, b) is read as one of these
OUTCOMES = ("neither", "first on second", "second on first")


class OcclusionConfig(Section):
    """Which regions are read (the scene graph's nodes: the same selection), and the CNN's sizes."""

    detector: str = "weights/region_detector"  # the region detector whose regions are read
    detector_sha256: str = ""  # of the detector weights it was trained on; filled in at training
    min_score: Unit = 0.2  # regions scored below this are not read
    max_nodes: Count = 20
    touch: Annotated[float, Field(ge=0)] = 2.0  # pixels: boxes this close count as overlapping
    size: Count = 48  # the square crop's side, in cells
    margin: Annotated[float, Field(ge=1)] = 1.1  # the crop's side over the pair's union's longer side
    channels: tuple[Count, ...] = (24, 48, 96, 160)
    hidden: Count = 128
    # read the depth map too (a sixth channel: each crop cell's height over the crop's lowest, in 5 cm): the upper
    # object is the nearer one where the boxes overlap
    depth: bool = False
    dropout: Unit = 0.1


class OcclusionTrainSettings(TrainSettings):
    validation_images: Count | None = 300
    extra_roots: tuple[str, ...] = ()  # more generated roots, every image of each trained on too
    jitter: Annotated[float, Field(ge=0, le=0.5)] = 0.05  # of each true box's size, so that it reads loose boxes too
    duplicates: Unit = 0.3  # share of the true boxes with a loose copy beside them (a duplicate detection)
    loose_jitter: Annotated[float, Field(ge=0, le=0.5)] = 0.15  # of those copies
    owner_weight: Annotated[float, Field(ge=0)] = 1.0  # of the loss on who each crop cell shows (instance masks)


class OcclusionEvalSettings(Section):
    """Nothing to set yet: the reader reads every touching pair of the regions it is given."""


class OcclusionRunConfig(RunConfig):
    model: OcclusionConfig = OcclusionConfig()
    train: OcclusionTrainSettings = OcclusionTrainSettings()
    eval: OcclusionEvalSettings = OcclusionEvalSettings()
