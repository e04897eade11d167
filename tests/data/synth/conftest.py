import pytest

from hitlgrasp.data.synth import physics


@pytest.fixture(scope="module")
def client():
    """A headless pybullet client shared by a module's tests."""
    cid = physics.connect()
    yield cid
    physics.pb.disconnect(cid)
