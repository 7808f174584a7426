"""The Cramér-Rao bound: its values for simple layouts, its refusals, and the estimator's error
with noisy contacts against it."""

import math

import numpy as np
import pytest

from adagrasp_drake import objects
from adagrasp_drake.objects.pose import PoseError
from adagrasp_drake.sensing.cramer_rao import cramer_rao_bound, position_rms_bound
from adagrasp_drake.sensing.estimation import estimate_pose_error, side_surface_points
from estimation_cases import (CUBOID_5, CYLINDER_4, IDENTITY, SPHERE_4, THUMB_VS_FINGERS, YAWED,
                              world_contacts)

NOISE_CASES = [
    ("sphere_d72", SPHERE_4, PoseError(0.015, -0.010)),
    ("cylinder_d40_h200", CYLINDER_4, PoseError(-0.030, 0.020)),
    ("cuboid_40x60x200", CUBOID_5, PoseError(0.0075, 0.0125, math.radians(-20.0))),
]


@pytest.mark.parametrize("name, layout, error", NOISE_CASES, ids=[c[0] for c in NOISE_CASES])
def test_rms_error_with_1_mm_noise_is_within_1_2_times_the_cramer_rao_bound(name, layout, error):
    obj = objects.get(name)
    sigma = 1e-3
    points, _, X_WO = world_contacts(obj, side_surface_points(obj, layout), error, YAWED)
    bound = position_rms_bound(obj, X_WO, points, sigma)
    rng = np.random.default_rng(20240611)
    squared = []
    for _ in range(200):
        estimate = estimate_pose_error(obj, YAWED, points + rng.normal(0.0, sigma, points.shape))
        assert estimate.valid, estimate.reason
        squared.append((estimate.dx - error.dx) ** 2 + (estimate.dy - error.dy) ** 2)
    rms = math.sqrt(np.mean(squared))
    assert 0.8 * bound < rms <= 1.2 * bound


def test_cramer_rao_bound_of_four_evenly_spread_cylinder_contacts_is_sigma_squared_over_two():
    obj = objects.get("cylinder_d40_h200")
    layout = tuple((azimuth, 0.1) for azimuth in (0.0, 90.0, 180.0, 270.0))
    error = PoseError(0.01, 0.02)
    points, _, X_WO = world_contacts(obj, side_surface_points(obj, layout), error, YAWED)
    covariance = cramer_rao_bound(obj, X_WO, points, 0.002)
    assert covariance == pytest.approx(np.eye(2) * 0.002**2 / 2.0, abs=1e-15)
    assert position_rms_bound(obj, X_WO, points, 0.002) == pytest.approx(0.002)


def test_cuboid_bound_counts_the_contacts_that_see_each_shift():
    obj = objects.get("cuboid_40x60x200")
    points, _, X_WO = world_contacts(obj, side_surface_points(obj, CUBOID_5), PoseError())
    covariance = cramer_rao_bound(obj, X_WO, points, 1e-3)
    # Four contacts on the x faces see dx, one on the y face sees dy; the angle is decoupled.
    assert covariance.shape == (3, 3)
    assert covariance[:2, :2] == pytest.approx(np.diag([1e-6 / 4.0, 1e-6]), abs=1e-15)


def test_knowing_the_angle_lowers_the_position_bound_of_an_asymmetric_layout():
    obj = objects.get("cuboid_40x60x200")
    layout = ((2, 0.3, 0.1), (0, 0.6, 0.1), (0, 0.9, 0.1), (1, 0.2, 0.1), (3, 0.7, 0.1))
    points, _, X_WO = world_contacts(obj, side_surface_points(obj, layout), PoseError())
    full = cramer_rao_bound(obj, X_WO, points, 1e-3)
    known_angle = cramer_rao_bound(obj, X_WO, points, 1e-3, components="position")
    assert known_angle.shape == (2, 2)
    assert np.trace(known_angle) < 0.99 * np.trace(full[:2, :2])


def test_cramer_rao_bound_refuses_points_that_cannot_see_a_shift():
    obj = objects.get("cuboid_40x60x200")
    points, _, X_WO = world_contacts(obj, side_surface_points(obj, THUMB_VS_FINGERS), PoseError())
    with pytest.raises(ValueError, match="cannot determine dy"):
        cramer_rao_bound(obj, X_WO, points, 1e-3)


def test_cramer_rao_bound_rejects_bad_sigma_and_points():
    obj = objects.get("sphere_d72")
    with pytest.raises(ValueError, match="sigma must be"):
        cramer_rao_bound(obj, IDENTITY, [[0.036, 0.0, 0.036]], -1.0)
    with pytest.raises(ValueError, match=r"points_world must be a finite \(N, 3\) array"):
        cramer_rao_bound(obj, IDENTITY, [0.036, 0.0, 0.036], 1e-3)
