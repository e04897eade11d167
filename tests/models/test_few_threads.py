import pytest
import torch

from hitlgrasp.models import few_threads as module
from hitlgrasp.models.few_threads import few_threads, use_few_threads
from hitlgrasp.models.region_detector.model import Regions
from hitlgrasp.models.scene_graph.config import SceneGraphConfig
from hitlgrasp.models.scene_graph.inference import graspable_nodes
from hitlgrasp.models.scene_graph.model import SceneGraphModel
from hitlgrasp.structures.scene import CLASSES


@pytest.fixture(autouse=True)
def few_threads_on():
    yield
    use_few_threads(True)


def test_the_block_runs_on_one_thread_and_the_count_comes_back(two_threads):
    with few_threads():
        assert torch.get_num_threads() == module.SMALL_WORK_THREADS == 1
    assert torch.get_num_threads() == 2


def test_the_count_comes_back_when_the_block_fails(two_threads):
    with pytest.raises(RuntimeError), few_threads():
        raise RuntimeError("a step failed")
    assert torch.get_num_threads() == 2


def test_turned_off_the_block_keeps_every_thread(two_threads):
    use_few_threads(False)
    with few_threads():
        assert torch.get_num_threads() == 2


def test_one_thread_stays_one_thread():
    saved = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        with few_threads():
            assert torch.get_num_threads() == 1
        assert torch.get_num_threads() == 1
    finally:
        torch.set_num_threads(saved)


def test_the_pipelines_small_steps_give_what_every_thread_gives(two_threads):
    """The scene graph's reading of a tiny scene on one thread matches the reading on every thread."""
    torch.manual_seed(0)
    regions = Regions(torch.tensor([[10.0, 10, 60, 50], [40, 30, 120, 90], [100, 20, 150, 70]]),
                      torch.tensor([0, 3, 5]), torch.tensor([0.9, 0.8, 0.7]), torch.randn(3, 16))
    # a region's input: its vector, its box and size as fractions of the image, its area, its class
    model = SceneGraphModel(SceneGraphConfig(input_dim=16 + 7 + len(CLASSES), hidden=16, rgcn_hidden=8,
                                             edge_threshold=0.0)).eval()
    reading = graspable_nodes(model, regions, 160, 120)
    assert len(reading[0]) == 3
    use_few_threads(False)
    every = graspable_nodes(model, regions, 160, 120)
    assert torch.equal(reading[0], every[0])
    assert torch.allclose(reading[1], every[1], atol=1e-6)
