import pytest
import torch

from hitlgrasp.data.grasp_dataset import GraspDataset
from hitlgrasp.data.transforms import flip_boxes
from hitlgrasp.models.grasp_detector import GraspDetector
from hitlgrasp.models.grasp_detector.roi_head import MIRRORED_CLASS, mirror_k
from hitlgrasp.structures.grasp import NUM_ANGLE_CLASSES, angle_difference, angle_from_class
from tiny import SAMPLE_SIM, tiny_config


def test_mirrored_class_is_the_negative_angle_and_its_own_inverse():
    assert MIRRORED_CLASS[0] == 0
    for c in range(1, NUM_ANGLE_CLASSES):
        assert angle_difference(angle_from_class(int(MIRRORED_CLASS[c])), -angle_from_class(c)) == 0
    assert torch.equal(MIRRORED_CLASS[MIRRORED_CLASS], torch.arange(NUM_ANGLE_CLASSES))


def test_flip_boxes_swaps_sides_and_round_trips():
    boxes = torch.tensor([[0.0, 5.0, 10.0, 20.0]])
    assert flip_boxes(boxes, 100).tolist() == [[90.0, 5.0, 100.0, 20.0]]
    assert torch.equal(flip_boxes(flip_boxes(boxes, 100), 100), boxes)


@pytest.fixture(scope="module")
def setup():
    torch.manual_seed(0)
    cfg = tiny_config(object_context=8)  # so that the second stage itself reads k
    sample = GraspDataset(SAMPLE_SIM, None, cfg.width, cfg.height)[0]
    model = GraspDetector(cfg).eval()
    return model, sample


def _head_outputs(model, image, proposals, k, width):
    with torch.no_grad():
        _, both = model._features(torch.cat([image, image.flip(3)]), [k] + mirror_k([k], width))
        return model.roi_head.predict(both[:1], [proposals], [k], both[1:], width)[0]


def test_flip_averaged_outputs_are_the_same_from_either_view(setup):
    """Averaging over both views makes a region and its mirror image score alike, angle mirrored:
    this holds only if classes, boxes and k are all mirrored correctly."""
    model, sample = setup
    width = sample.image.shape[2]
    proposals = torch.tensor([[10.0, 10.0, 30.0, 22.0], [40.0, 30.0, 60.0, 50.0], [5.0, 40.0, 25.0, 70.0]])
    k = sample.object_boxes[0]
    a = _head_outputs(model, sample.image[None], proposals, k, width)
    mirrored_k = flip_boxes(k[None], width)[0]
    b = _head_outputs(model, sample.image[None].flip(3), flip_boxes(proposals, width), mirrored_k, width)
    assert torch.allclose(a["score"], b["score"], atol=1e-5)
    assert torch.allclose(a["grasp_conf"], b["grasp_conf"], atol=1e-5)
    assert torch.allclose(a["boxes"], flip_boxes(b["boxes"], width), atol=1e-3)
    assert torch.allclose(a["angle_prob"], b["angle_prob"], atol=1e-5)
    assert torch.equal(a["classes"], MIRRORED_CLASS[b["classes"]])


def test_flip_test_changes_the_scores_and_keeps_them_ranked(setup):
    model, sample = setup
    k = [sample.object_boxes[0]]
    plain = model.predict(sample.image[None], k, top=5)[0]
    flipped = model.predict(sample.image[None], k, top=5, flip_test=True)[0]
    assert 0 < len(flipped) <= 5
    assert [p.score for p in flipped] == sorted((p.score for p in flipped), reverse=True)
    assert [p.score for p in flipped] != [p.score for p in plain]


def test_the_flip_from_cached_features_is_predicts_flip(setup):
    model, sample = setup
    k = [sample.object_boxes[0]]
    image = sample.image[None]
    visual = model.image_features(torch.cat([image, image.flip(3)]))
    size = tuple(image.shape[2:])
    cached = model.predict_from_features(visual[:1], size, k, top=5, mirrored_visual=visual[1:])[0]
    direct = model.predict(image, k, top=5, flip_test=True)[0]
    assert len(cached) == len(direct) > 0
    for a, b in zip(cached, direct):
        assert abs(a.score - b.score) < 1e-4 and abs(a.grasp.x - b.grasp.x) < 1e-2


def test_flip_of_the_best_proposals_only_averages_those_and_keeps_the_rest(setup):
    """``flip_proposals`` N: the N best proposals by the image's own score get the full flip's outputs, the
    others the image's own (what the flip costs falls with N; the committed N was chosen on val)."""
    model, sample = setup
    width = sample.image.shape[2]
    proposals = torch.tensor([[10.0, 10.0, 30.0, 22.0], [40.0, 30.0, 60.0, 50.0], [5.0, 40.0, 25.0, 70.0],
                              [50.0, 5.0, 70.0, 15.0]])
    k = sample.object_boxes[0]
    image = sample.image[None]
    with torch.no_grad():
        _, both = model._features(torch.cat([image, image.flip(3)]), [k] + mirror_k([k], width))
        own = model.roi_head.predict(both[:1], [proposals], [k])[0]
        full = model.roi_head.predict(both[:1], [proposals], [k], both[1:], width)[0]
        model.roi_head.flip_proposals = 2
        try:
            some = model.roi_head.predict(both[:1], [proposals], [k], both[1:], width)[0]
        finally:
            model.roi_head.flip_proposals = 0
    best = own["score"].topk(2).indices
    rest = torch.tensor([i for i in range(len(proposals)) if i not in best.tolist()])
    for name in ("score", "grasp_conf", "boxes", "classes"):
        assert torch.allclose(some[name][best].float(), full[name][best].float(), atol=1e-5), name
        assert torch.allclose(some[name][rest].float(), own[name][rest].float(), atol=1e-5), name
    assert not torch.allclose(full["score"][rest], own["score"][rest])
