from types import SimpleNamespace

import numpy as np

from hitlgrasp.data.synth import physics
from hitlgrasp.data.synth.annotate import GRASP_SPACING, ROUND_ANGLES, object_grasps, part_candidates
from hitlgrasp.data.synth.camera import Camera
from hitlgrasp.data.synth.catalogue import Part


def test_a_long_box_gets_grasps_close_together_along_its_length():
    remote = Part("box", (0.1, 0.025, 0.012))  # 20 cm long, 5 cm wide, lying flat
    candidates = part_candidates(remote, np.zeros(3), np.eye(3))
    along = sorted(c.centre[0] for c in candidates)
    assert len(along) >= 7
    assert max(np.diff(along)) <= GRASP_SPACING + 1e-9
    assert all(abs(c.closing[1]) == 1 and abs(c.width - 0.05) < 1e-9 for c in candidates)  # across the width
    assert max(along) > 0.06  # the ends are covered, not just the middle


def test_round_parts_get_a_grasp_every_30_degrees():
    apple = Part("sphere", (0.04,))
    candidates = part_candidates(apple, np.zeros(3), np.eye(3))
    angles = sorted(round(np.degrees(np.arctan2(c.closing[1], c.closing[0]))) for c in candidates)
    assert angles == [round(a) for a in ROUND_ANGLES]


def test_a_slab_too_wide_to_grasp_is_pinched_at_its_rims():
    notebook = Part("box", (0.1, 0.07, 0.005))
    candidates = part_candidates(notebook, np.zeros(3), np.eye(3))
    assert len(candidates) == 4 and all(c.width < 0.03 for c in candidates)


def test_an_object_keeps_every_visible_grasp_however_many(client):
    """Labels GRASP_SPACING apart let any grasp along a part match one; dropping some would break that."""
    physics.reset(client)
    bars = [Part("box", (0.1, 0.025, 0.012), position=(0.0, y, 0.0)) for y in (-0.09, -0.03, 0.03, 0.09)]
    body = physics.build_body(client, bars, ((0.0, 0.0, 0.012), (0.0, 0.0, 0.0, 1.0)))
    camera = Camera.looking_down(320, 240, 60.0, 0.7, 89.0, 0.0)
    sim = SimpleNamespace(client=client, camera=camera, segmentation=np.full((240, 320), body))
    expected = sum(len(part_candidates(part, pos, rot))
                   for part, (pos, rot) in zip(bars, physics.part_world_poses(client, body, bars)))
    assert expected > 24
    assert len(object_grasps(sim, body, bars)) == expected
