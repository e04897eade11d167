import math

import numpy as np
import pytest

from hitlgrasp.structures.grasp import (
    NUM_ANGLE_CLASSES,
    Grasp,
    angle_class,
    angle_difference,
    angle_from_class,
    fold_angle,
    is_correct_grasp,
)


@pytest.mark.parametrize("theta", [-89.0, -45.0, 0.0, 30.0, 89.9, 90.0])
def test_params_to_corners_to_params_round_trip(theta):
    g = Grasp(100.0, 50.0, theta, 40.0, 12.0)
    back = Grasp.from_corners(g.corners())
    assert back.x == pytest.approx(g.x) and back.y == pytest.approx(g.y)
    assert back.w == pytest.approx(g.w) and back.h == pytest.approx(g.h)
    assert angle_difference(back.theta, g.theta) == pytest.approx(0.0, abs=1e-9)


def test_corners_to_params_to_corners_round_trip():
    corners = np.array([[10.0, 20.0], [40.0, 10.0], [43.0, 19.0], [13.0, 29.0]])
    again = Grasp.from_corners(corners).corners()
    np.testing.assert_allclose(again, corners, atol=1e-9)


def test_angle_is_counter_clockwise_with_y_down():
    # p0 -> p1 goes right and up on screen (y decreases): a positive angle.
    g = Grasp.from_corners([[0, 10], [10, 0], [15, 5], [5, 15]])
    assert g.theta == pytest.approx(45.0)
    assert g.w == pytest.approx(math.hypot(10, 10))


def test_fold_angle_into_half_open_interval():
    assert fold_angle(-90.0) == 90.0
    assert fold_angle(135.0) == -45.0
    assert fold_angle(270.0) == 90.0


@pytest.mark.parametrize("cls", range(1, NUM_ANGLE_CLASSES))
def test_angle_class_round_trip_every_class(cls):
    assert angle_class(angle_from_class(cls)) == cls


def test_angle_classes_are_ten_degree_bins_and_vertical_collapses():
    assert angle_class(0.0) == 10
    assert angle_class(4.9) == 10 and angle_class(5.1) == 11
    assert angle_class(90.0) == angle_class(-89.0) == 1
    assert {angle_class(t) for t in np.arange(-89.5, 90.5, 0.5)} == set(range(1, NUM_ANGLE_CLASSES))
    with pytest.raises(ValueError):
        angle_from_class(0)


def test_axis_aligned_box_round_trip():
    g = Grasp(50, 60, 30, 20, 8)
    assert g.axis_aligned_box() == (40, 56, 60, 64)
    back = Grasp.from_axis_aligned(g.axis_aligned_box(), g.theta)
    assert back == g


def test_jaccard_exact_for_known_overlaps():
    a = Grasp(0, 0, 0, 10, 10)
    assert a.jaccard(a) == pytest.approx(1.0)
    shifted = Grasp(5, 0, 0, 10, 10)  # half overlap: 50 / 150
    assert a.jaccard(shifted) == pytest.approx(1 / 3)
    rotated = Grasp(0, 0, 45, 10, 10)  # square in square rotated: octagon
    octagon = 100 * (2 * math.sqrt(2) - 2)
    assert a.jaccard(rotated) == pytest.approx(octagon / (200 - octagon))


def test_correct_grasp_thresholds_and_angle_modulo_180():
    truth = Grasp(50, 50, 85, 30, 10)
    assert is_correct_grasp(Grasp(50, 50, -80, 30, 10), truth)  # 15 degrees apart modulo 180
    assert not is_correct_grasp(Grasp(50, 50, 50, 30, 10), truth)  # 35 degrees apart
    assert not is_correct_grasp(Grasp(90, 50, 85, 30, 10), truth)  # no overlap


def test_invalid_grasp_rejected():
    with pytest.raises(ValueError):
        Grasp(0, 0, 0, 0, 5)
    with pytest.raises(ValueError):
        Grasp(float("nan"), 0, 0, 5, 5)
