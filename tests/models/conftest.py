import pytest
import torch


@pytest.fixture
def two_threads():
    """torch on two threads for the test, the count as it was afterwards."""
    saved = torch.get_num_threads()
    torch.set_num_threads(2)
    yield
    torch.set_num_threads(saved)
