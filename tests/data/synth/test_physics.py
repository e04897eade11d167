import numpy as np

from hitlgrasp.data.synth import physics
from hitlgrasp.data.synth.catalogue import Part


def test_settle_stops_once_a_dropped_box_is_still():
    client = physics.connect()
    try:
        physics.reset(client)
        physics.add_table(client, (0.8, 0.8, 0.8, 1.0), None)
        body = physics.build_body(client, [Part("box", (0.03, 0.02, 0.01))], ((0, 0, 0.02), (0, 0, 0, 1)))
        steps = physics.settle(client, [body], max_steps=2400, min_steps=24)
        assert 24 <= steps < 2400
        assert physics.at_rest(client, [body])
        low, _ = physics.aabb(client, body)
        assert abs(low[2]) < 0.003  # on the table, not still falling
    finally:
        physics.pb.disconnect(client)


def test_settle_runs_at_least_min_steps_even_when_still():
    client = physics.connect()
    try:
        physics.reset(client)
        body = physics.build_body(client, [Part("sphere", (0.02,))], ((0, 0, 0.5), (0, 0, 0, 1)))
        assert physics.settle(client, [body], max_steps=60, min_steps=60) == 60
        assert np.linalg.norm(physics.pb.getBaseVelocity(body, physicsClientId=client)[0]) > 0.1  # falling
    finally:
        physics.pb.disconnect(client)
