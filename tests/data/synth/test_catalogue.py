import random

import pytest

from hitlgrasp.data.synth import physics
from hitlgrasp.data.synth.catalogue import BUILDERS, make_parts
from hitlgrasp.structures.scene import CLASSES


@pytest.mark.parametrize("name", CLASSES)
def test_every_class_builds_a_body_of_plausible_size(client, name):
    physics.reset(client)
    parts = make_parts(name, random.Random(0))
    assert parts and all(min(p.size) > 0 for p in parts)
    assert any(p.graspable for p in parts)
    body = physics.build_body(client, parts, ((0, 0, 0.5), (0, 0, 0, 1)))
    low, high = physics.aabb(client, body)
    extent = high - low
    assert 0.02 < extent.max() < 0.35, (name, extent)


def test_instances_vary_and_apple_is_about_8cm():
    radii = {make_parts("apple", random.Random(s))[0].size[0] for s in range(10)}
    assert len(radii) == 10 and all(0.03 <= r <= 0.05 for r in radii)
    assert len(BUILDERS) == 31
