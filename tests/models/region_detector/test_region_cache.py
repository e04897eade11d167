import pytest
import torch

from hitlgrasp.models.region_detector.cache import cached_regions
from hitlgrasp.models.region_detector.config import RegionDetectorConfig
from hitlgrasp.models.region_detector.inputs import input_size, region_inputs
from hitlgrasp.models.region_detector.model import Regions


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("HITLGRASP_CACHE", str(tmp_path / "cache"))


def test_region_inputs_hold_features_box_geometry_and_class():
    regions = Regions(torch.tensor([[0.0, 0.0, 160.0, 120.0]]), torch.tensor([2]), torch.tensor([0.9]),
                      torch.ones(1, 5))
    x = region_inputs(regions, 320, 240, class_features=True)
    assert x.shape == (1, input_size(5, True))
    assert torch.allclose(x[0, 5:12], torch.tensor([0, 0, 0.5, 0.5, 0.5, 0.5, 0.25]))
    assert x[0, 12 + 2] == pytest.approx(0.9) and x[0, 12:].sum() == pytest.approx(0.9)


def test_regions_are_detected_once_then_read_from_the_cache(tmp_path):
    image = tmp_path / "a.jpg"
    image.write_bytes(b"x")

    class Counting:
        calls = 0
        config = RegionDetectorConfig()

        def eval(self):
            return self

        def detect(self, images):
            Counting.calls += 1
            return [Regions(torch.zeros(1, 4), torch.zeros(1, dtype=torch.long), torch.ones(1), torch.ones(1, 3))]

    for _ in range(2):
        found = cached_regions(Counting(), "abc", [image], lambda idx: torch.zeros(len(idx), 3, 4, 4), progress=False)
        assert len(found) == 1 and found[0].features.shape == (1, 3)
    assert Counting.calls == 1
    image.write_bytes(b"xy")  # the image changed: detect again
    cached_regions(Counting(), "abc", [image], lambda idx: torch.zeros(len(idx), 3, 4, 4), progress=False)
    assert Counting.calls == 2
    Counting.config = RegionDetectorConfig(rpn_post_nms_test=100)  # other settings, other regions: detect again
    cached_regions(Counting(), "abc", [image], lambda idx: torch.zeros(len(idx), 3, 4, 4), progress=False)
    assert Counting.calls == 3


def test_the_cache_keeps_every_class_score_of_a_region(tmp_path):
    image = tmp_path / "a.jpg"
    image.write_bytes(b"x")
    scores = torch.tensor([[0.1, 0.7, 0.2]])

    class Scoring:
        config = RegionDetectorConfig()

        def eval(self):
            return self

        def detect(self, images):
            return [Regions(torch.zeros(1, 4), torch.ones(1, dtype=torch.long), torch.tensor([0.7]), torch.ones(1, 3),
                            scores)]

    for _ in range(2):  # detected, then read back
        found = cached_regions(Scoring(), "abc", [image], lambda idx: torch.zeros(len(idx), 3, 4, 4), progress=False)
        assert torch.allclose(found[0].class_scores, scores, atol=1e-3)
