"""The robot holds its explanation's relation to the scene graphs before it speaks (beyond the paper).

The beam ranker and the region check hold a sentence to the detected boxes: "A on the left of B" is borne out when
some detected A's box centre lies left of some B's, and "A on B" when their boxes overlap, which cannot tell which
object is on top. The scene graphs' message passing names each pair's predicate from both regions' vectors and
how their boxes lie, and in the forty-fourth session's pilot it told true relations from false ones that the boxes
let through (docs/captioner.md). So of its ``beams`` best explanations the robot says the first whose relation the
graphs, averaged, give at least ``threshold`` for some pair of detected regions that bears it out; when none does,
its first, as before. The graph files are read once per process.
"""

from __future__ import annotations

import functools
from pathlib import Path

from hitlgrasp.language.checker import DescriptionError, parse_description
from hitlgrasp.models.captioner.config import RelationCheck
from hitlgrasp.models.captioner.model import Caption
from hitlgrasp.models.captioner.region_check import backing
from hitlgrasp.models.region_detector.model import Regions
from hitlgrasp.models.scene_graph.inference import GraphNodes, graspable_nodes, relation_probability
from hitlgrasp.paths import WEIGHTS


@functools.cache
def _graph_models(stems: tuple[str, ...], detector_sha256: str) -> tuple:
    from hitlgrasp.engine.checkpoint import CheckpointError
    from hitlgrasp.registry import load

    models = []
    for stem in stems:
        try:
            loaded = load(Path(stem))
        except CheckpointError as err:
            raise ValueError(f"the relation check's scene graph cannot be read: {err}") from err
        if loaded.spec.name != "scenegraph":
            raise ValueError(f"the relation check's {stem} is a {loaded.spec.name} checkpoint, not a scene graph")
        models.append(same_detector(loaded.model, stem, detector_sha256))
    return tuple(models)


def same_detector(graph: object, stem: str | Path, detector_sha256: str) -> object:
    """``graph``, or a ValueError where it reads another region detector's regions than the captioner's."""
    if detector_sha256 and graph.config.detector_sha256 != detector_sha256:
        raise ValueError(f"the relation check's scene graph {stem} reads another region detector's regions "
                         "than the captioner")
    return graph


def graph_paths(check: RelationCheck) -> list[Path]:
    """The check's scene-graph checkpoint stems (named in weights/, or absolute), resolved."""
    return [(WEIGHTS / g).resolve() for g in check.graphs]


def graph_models(check: RelationCheck, detector_sha256: str) -> tuple:
    """The check's scene graphs, loaded once; ValueError when one is not a scene graph of the captioner's
    detector."""
    return _graph_models(tuple(str(p) for p in graph_paths(check)), detector_sha256)


def relation_support(text: str, read: Regions, graphs: list[GraphNodes], min_score: float) -> float:
    """The best, over the pairs of detected regions that bear ``text`` out (region_check.backing), of the graphs'
    mean probability of its relation from subject to object (a graph that does not see the pair counts 0); 0 for a
    sentence with no such pair or that cannot be read."""
    try:
        relation = parse_description(text).relation
    except DescriptionError:
        return 0.0
    found = backing(text, read, min_score)
    return max((sum(relation_probability(g, found.boxes[s].tolist(), found.boxes[o].tolist(), relation)
                    for g in graphs) / len(graphs) for s, o in found.pairs), default=0.0)


def read_graphs(check: RelationCheck, models: tuple, regions: Regions) -> list[GraphNodes]:
    """Each of the check's scene graphs' reading of the detector's ``regions`` (with their vectors)."""
    return [graspable_nodes(model, regions, check.width, check.height) for model in models]


def check_relations(beams: list[Caption], read: Regions, graphs: list[GraphNodes], check: RelationCheck,
                    min_score: float) -> list[Caption]:
    """``beams`` (in the order the robot would say them) with the first of the ``check.beams`` best whose relation
    the ``graphs`` bear out moved to the front (unchanged when none is). ``read``: the regions the sentences are
    held to (region_check.backing)."""
    for k, beam in enumerate(beams[:check.beams]):
        if relation_support(beam.text, read, graphs, min_score) >= check.threshold:
            return [beam] + beams[:k] + beams[k + 1:]
    return beams
