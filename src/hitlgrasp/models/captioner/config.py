"""Configuration of the captioner: M² (Cornia et al. 2020) over the region detector's regions."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, field_validator, model_validator

from hitlgrasp.config import RunConfig, Section
from hitlgrasp.engine.settings import TrainSettings

Count = Annotated[int, Field(ge=1)]
Unit = Annotated[float, Field(ge=0, lt=1)]
BEAM_FEATURES = 57  # what beam_ranker.beam_features reads of one beam
# a ranker reads the first N of them (features are only ever appended): 20 before the image-edge features,
# 22 before the subject's class, 53 before the pair's shape (one class named twice, one box inside the other)
RANKER_SIZES = (20, 22, 53, BEAM_FEATURES)


class BeamRanker(Section):
    """A fitted ranker: standardisation, weights (bias last), and the detector input size it was fitted at."""

    width: int
    height: int
    mean: list[float]
    scale: list[float]
    weights: list[float]

    @model_validator(mode="after")
    def _sizes_agree(self) -> BeamRanker:
        n = len(self.mean)
        if not (n in RANKER_SIZES and len(self.scale) == n and len(self.weights) == n + 1):
            raise ValueError(f"a beam ranker has N means and scales and N + 1 weights, N one of {RANKER_SIZES}")
        if min(self.scale) <= 0:
            raise ValueError("a beam ranker's scales are positive")
        return self

    def score(self, features: list[float]) -> float:
        """The predicted log-odds that the beam is right, from the first of ``features`` that it was fitted on."""
        if len(features) < len(self.mean):
            raise ValueError(f"this ranker reads {len(self.mean)} features of a beam, not {len(features)}")
        standard = [(f - m) / s for f, m, s in zip(features, self.mean, self.scale)]
        return sum(w * x for w, x in zip(self.weights, standard)) + self.weights[-1]


class RelationCheck(Section):
    """The robot's check of its explanation's relation against the scene graphs (relation_check.py): how many of
    its best explanations it weighs, the graphs' probability of the relation at which it says one, the scene-graph
    files (stems in weights/, or absolute) and the detector input size they read the regions at."""

    beams: Count
    threshold: Annotated[float, Field(ge=0, le=1)]
    graphs: tuple[str, ...]
    width: Count
    height: Count

    @field_validator("graphs")
    @classmethod
    def _some_graphs(cls, graphs: tuple[str, ...]) -> tuple[str, ...]:
        if not graphs or not all(graphs):
            raise ValueError("the relation check reads at least one scene-graph file")
        return graphs


class CaptionerConfig(Section):
    """Memory-augmented encoder over region features + box features, meshed decoder, beam search."""

    # the region detector whose regions the captioner reads (a checkpoint stem; relative: to the project)
    detector: str = "weights/region_detector"
    detector_sha256: str = ""  # of the detector weights it was trained on; filled in at training
    input_dim: Annotated[int, Field(ge=0)] = 0  # of one region's input vector; filled in at training
    # besides the paper's region and box features, each region's detected class (one-hot times its score)
    class_features: bool = True
    # bias the encoder's attention by how each pair of boxes lies (model.py GeometryBias); off in files
    # trained before it existed
    geometry_attention: bool = False
    d_model: Count = 256
    layers: Count = 3
    heads: Count = 8
    memory_slots: Annotated[int, Field(ge=0)] = 40  # learned keys and values added to every encoder attention
    feedforward: Count = 512
    dropout: Unit = 0.1
    max_words: Count = 12
    beam_size: Count = 3
    # say the most probable beam whose relation the detected regions bear out (region_check.py), regions
    # scored at least region_min_score; off: the most probable beam
    region_check: bool = True
    region_min_score: Unit = 0.3
    # of the beams borne out, the highest log-probability + support_weight * log(the two named regions'
    # detection scores); 0: the most probable
    support_weight: Annotated[float, Field(ge=0)] = 0.0
    # beam search names only classes of regions scored at least region_min_score (region_check.py)
    detected_classes_only: bool = False
    # the rules above read each region as every class the detector scores it as, not only the classes it
    # offered it as (region_check.every_reading)
    every_class: bool = False
    # a learnt choice among the beams instead of the rules above (beam_ranker.py); None: the rules
    beam_ranker: BeamRanker | None = None
    # after the choice above, the robot holds its best explanations' relations to the scene graphs; None: it does not
    relation_check: RelationCheck | None = None
    vocabulary: tuple[str, ...] = ()  # words of the training targets, built at training


class CaptionerTrainSettings(TrainSettings):
    # "xe": cross entropy on the targets; "scst": self-critical training (start it from an xe run's weights
    # with train.init_from; the model section then comes from that run)
    phase: Literal["xe", "scst"] = "xe"
    targets_per_image: Count = 8  # target sentences drawn per image and step (xe)
    samples_per_image: Annotated[int, Field(ge=2)] = 5  # sentences sampled per image (scst; their mean is the baseline)
    # how the CIDEr-D reward is weighted by subjects (scst): "none" (plain CIDEr-D); "batch" (the paper: times
    # the share of the batch's sampled sentences whose subject is collision-free); "sentence" (times 1 when
    # that sentence's subject is collision-free, else 0); "checked" (times 1 when the sentence checker finds
    # the sentence true in the scene with a collision-free subject, else 0)
    subject_reward: Literal["none", "batch", "sentence", "checked"] = "batch"
    # also train on the mirrored images (their regions detected once and cached), targets with left and right swapped
    flip: bool = False
    validation_images: Count | None = 200


class CaptionerEvalSettings(Section):
    batch_size: Count = 16


class CaptionerRunConfig(RunConfig):
    model: CaptionerConfig = CaptionerConfig()
    train: CaptionerTrainSettings = CaptionerTrainSettings()
    eval: CaptionerEvalSettings = CaptionerEvalSettings()
