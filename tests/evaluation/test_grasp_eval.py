import pytest

from hitlgrasp.data.grasp_dataset import GraspDataset
from hitlgrasp.evaluation.grasp_eval import evaluate_grasps, make_query, oracle_target
from hitlgrasp.models.grasp_detector.model import GraspPrediction
from hitlgrasp.structures.grasp import Grasp
from hitlgrasp.structures.scene import CLASSES
from tiny import SAMPLE_SIM, tiny_config


@pytest.fixture(scope="module")
def samples():
    cfg = tiny_config()
    data = GraspDataset(SAMPLE_SIM, None, cfg.width, cfg.height)
    return [data[i] for i in range(len(data))]


class Replay:
    """A stand-in detector that returns the ground truth of the k object (or nothing useful)."""

    def __init__(self, samples, perfect: bool):
        self.by_k, self.class_of = {}, {}
        for s in samples:
            pos = oracle_target(s)
            if pos is not None:
                index = int(s.object_index[pos])
                self.by_k[tuple(s.object_boxes[pos].tolist())] = [
                    g for g, o in zip(s.grasps, s.targets["object"].tolist()) if o == index]
                self.class_of[tuple(s.object_boxes[pos].tolist())] = CLASSES.index(s.class_name(pos))
        self.perfect, self.classes_told = perfect, []

    def eval(self):
        return self

    def predict(self, images, ks, top=10, flip_test=False, k_classes=None):
        self.classes_told += [None] * len(ks) if k_classes is None else [
            c == self.class_of[tuple(k.tolist())] for k, c in zip(ks, k_classes)]
        out = []
        for k in ks:
            grasps = self.by_k[tuple(k.tolist())] if self.perfect else [Grasp(1, 1, 0, 3, 3)]
            out.append([GraspPrediction(g, 1.0, 1.0, 1.0) for g in grasps[:top]])
        return out


def test_oracle_query_targets_a_collision_free_object(samples):
    for s in samples:
        query = make_query(s, "oracle")
        if query is None:
            continue
        pos = oracle_target(s)
        assert bool(s.collision_free[pos]) and query.truths


def test_end2end_scores_the_same_target_as_oracle(samples):
    asked = 0
    for s in samples:
        oracle, end2end = make_query(s, "oracle"), make_query(s, "end2end")
        assert (oracle is None) == (end2end is None)
        if oracle is not None:
            asked += 1
            assert end2end.k is None and end2end.truths == oracle.truths
    assert asked > 10


def test_any_free_end2end_accepts_every_surface_grasp(samples):
    wider = 0
    for s in samples:
        query = make_query(s, "end2end", any_free=True)
        if query is not None:
            surface = [g for g, f in zip(s.grasps, s.targets["surface"].tolist()) if f]
            assert query.truths == surface
            wider += len(query.truths) > len(make_query(s, "end2end").truths)
    assert wider > 0
    with pytest.raises(ValueError, match="end2end only"):
        make_query(samples[0], "oracle", any_free=True)


def test_perfect_and_useless_detectors(samples):
    replay = Replay(samples, True)
    perfect = evaluate_grasps(replay, samples, "oracle")
    assert perfect["R@1"] == 100.0 and perfect["images"] > 10
    assert replay.classes_told and all(replay.classes_told)  # the oracle also names k's labelled class
    unnamed = Replay(samples, True)
    evaluate_grasps(unnamed, samples, "oracle", name_k=False)
    assert set(unnamed.classes_told) == {None}
    useless = evaluate_grasps(Replay(samples, False), samples, "oracle")
    assert useless["R@1"] == 0.0 and useless["P@10"] == 0.0
