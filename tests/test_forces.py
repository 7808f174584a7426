"""Grasp force distribution: balance, cones and limits, the minimax optimum, infeasible grasps."""

import dataclasses
import math

import numpy as np
import pytest

from adagrasp_drake.grasp.forces import GraspForceError, grasp_forces, weight_held

RADIUS = 0.036
G = 9.81


def thumb_and_four_fingers():
    """Four fingers at -30..30° on the +x side of the Φ72 sphere's equator, the thumb opposite."""
    angles = np.radians([-30.0, -10.0, 10.0, 30.0])
    fingers = RADIUS * np.column_stack((np.cos(angles), np.sin(angles), np.zeros(4)))
    points = np.vstack((fingers, [-RADIUS, 0.0, 0.0]))
    return points, -points / RADIUS


def pinch():
    """Two fingers pinching the sphere's equator along x."""
    points = np.array([[RADIUS, 0.0, 0.0], [-RADIUS, 0.0, 0.0]])
    return points, -points / RADIUS


def assert_holds(
    result, points, normals, mu, mass, center, *, safety_factor=2.0, low=0.5, high=10.0
):
    forces = result.contact_forces
    # Balance: the fingers supply safety_factor x the weight, with no torque about the centre.
    np.testing.assert_allclose(forces.sum(axis=0), [0.0, 0.0, safety_factor * mass * G], atol=1e-7)
    np.testing.assert_allclose(np.cross(points - center, forces).sum(axis=0), 0.0, atol=1e-9)
    # Cones: the normal part is the reported normal force, the tangential part at most mu times it.
    along = np.einsum("ij,ij->i", forces, normals)
    np.testing.assert_allclose(along, result.normal_forces, atol=1e-9)
    tangential = np.linalg.norm(forces - along[:, None] * normals, axis=1)
    assert (tangential <= mu * along + 1e-9).all()
    assert (result.normal_forces >= low - 1e-9).all()
    assert (result.normal_forces <= high + 1e-9).all()
    assert result.max_normal_force == pytest.approx(result.normal_forces.max())


def test_thumb_opposing_four_fingers_holds_twice_the_weight_within_cones_and_limits():
    points, normals = thumb_and_four_fingers()
    result = grasp_forces(points, normals, 1.0, mass=0.2, center=np.zeros(3))
    assert_holds(result, points, normals, 1.0, 0.2, np.zeros(3))
    assert result.safety_factor == 2.0  # exact: the default argument, passed through
    # The thumb balances the fingers' inward push: it carries the largest normal force.
    assert int(np.argmax(result.normal_forces)) == 4


def test_off_centre_mass_is_balanced_in_torque_too():
    points, normals = thumb_and_four_fingers()
    center = np.array([0.004, -0.003, 0.002])
    result = grasp_forces(
        points, normals, 0.8, mass=0.15, center=center, safety_factor=1.5, min_force=0.2
    )
    assert_holds(result, points, normals, 0.8, 0.15, center, safety_factor=1.5, low=0.2)


def test_pinch_needs_the_derived_normal_force():
    # x balance gives equal normal forces F, torque balance about y equal lifts, so each finger
    # lifts half of 2 m g; the octagon has an edge straight up, so the lift reaches mu F:
    # F = 2 m g / (2 mu).
    points, normals = pinch()
    result = grasp_forces(points, normals, 0.5, mass=0.1, center=np.zeros(3))
    np.testing.assert_allclose(result.normal_forces, 2 * 0.1 * G / (2 * 0.5), rtol=1e-9)
    assert_holds(result, points, normals, 0.5, 0.1, np.zeros(3))


def test_largest_normal_force_is_the_smallest_possible():
    points, normals = thumb_and_four_fingers()
    result = grasp_forces(points, normals, 0.6, mass=0.3, center=np.zeros(3))
    with pytest.raises(GraspForceError, match="too heavy"):
        lower = 0.999 * result.max_normal_force
        grasp_forces(points, normals, 0.6, mass=0.3, center=np.zeros(3), max_force=lower)


def test_too_heavy_object_is_reported_not_clipped():
    points, normals = thumb_and_four_fingers()
    message = r"too heavy: .*50 kg needs a normal force of [\d.]+ N .*max_force = 10 N"
    with pytest.raises(GraspForceError, match=message):
        grasp_forces(points, normals, 1.0, mass=50.0, center=np.zeros(3))


def test_grasp_force_error_is_a_value_error():
    assert issubclass(GraspForceError, ValueError)


def test_frictionless_pinch_cannot_hold_the_weight():
    points, normals = pinch()
    with pytest.raises(GraspForceError, match="cannot balance .* friction cones"):
        grasp_forces(points, normals, 0.0, mass=0.1, center=np.zeros(3))


def test_fingers_only_from_below_cannot_press_with_the_minimum_force():
    # Three fingers under a 50 g object: at 0.5 N each they would lift 1.5 N > 2 m g = 0.98 N, and
    # nothing presses back down (not force closure).
    points = np.array([[0.02, 0.0, -0.03], [-0.01, 0.017, -0.03], [-0.01, -0.017, -0.03]])
    normals = np.tile([0.0, 0.0, 1.0], (3, 1))
    with pytest.raises(GraspForceError, match="below min_force = 0.5 N"):
        grasp_forces(points, normals, 0.5, mass=0.05, center=np.zeros(3))
    result = grasp_forces(points, normals, 0.5, mass=0.05, center=np.zeros(3), min_force=0.0)
    assert result.normal_forces.sum() == pytest.approx(2 * 0.05 * G, rel=1e-9)


def test_result_is_frozen_and_read_only():
    points, normals = pinch()
    result = grasp_forces(points, normals, 0.5, mass=0.1, center=np.zeros(3))
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.max_normal_force = 0.0
    with pytest.raises(ValueError):
        result.normal_forces[0] = 0.0


@pytest.mark.parametrize(
    "change, field",
    [
        (dict(mass=0.0), "mass"),
        (dict(mass=float("nan")), "mass"),
        (dict(safety_factor=0.5), "safety_factor"),
        (dict(max_force=0.0), "max_force"),
        (dict(min_force=-1.0), "min_force"),
        (dict(min_force=11.0), "min_force"),
        (dict(gravity=(0.0, -9.81)), "gravity"),
        (dict(center=(0.0, 0.0)), "center"),
        (dict(mu=-0.5), "mu"),
        (dict(n_edges=2), "n_edges"),
        (dict(points=np.zeros((2, 2))), "points"),
        (dict(normals=np.array([[-2.0, 0.0, 0.0], [1.0, 0.0, 0.0]])), "normals"),
    ],
)
def test_bad_input_is_rejected_naming_the_field(change, field):
    points, normals = pinch()
    base = dict(points=points, normals=normals, mu=0.5, mass=0.1, center=np.zeros(3))
    arguments = {**base, **change}
    with pytest.raises(ValueError, match=rf"^{field}\b"):
        grasp_forces(**arguments)


def test_random_force_closure_grasps_are_held_with_the_lowest_largest_force():
    rng = np.random.default_rng(8)
    held = 0
    for _ in range(30):
        while True:
            directions = rng.normal(size=(5, 3))
            directions /= np.linalg.norm(directions, axis=1, keepdims=True)
            if np.linalg.norm(directions.mean(axis=0)) < 0.3:
                break
        points, normals = RADIUS * directions, -directions
        mu = rng.uniform(0.4, 1.0)
        try:
            result = grasp_forces(points, normals, mu, mass=0.1, center=np.zeros(3))
        except GraspForceError:
            continue
        assert_holds(result, points, normals, mu, 0.1, np.zeros(3))
        assert math.isfinite(result.max_normal_force)
        held += 1
    assert held >= 20


def _pinch(half_width=0.02):
    """Two fingertips squeezing a body along x through its centre of mass at the origin."""
    points = np.array([[half_width, 0.0, 0.0], [-half_width, 0.0, 0.0]])
    normals = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    return points, normals


def test_a_pinch_holds_the_weight_exactly_when_its_capped_forces_give_enough_friction():
    points, normals = _pinch()
    mass, mu = 0.2, 0.5  # weight 1.962 N: friction 2 mu F >= m g needs F >= 1.962 N
    assert weight_held(points, normals, mu, [2.1, 2.1], mass=mass, center=[0, 0, 0])
    assert not weight_held(points, normals, mu, [1.8, 1.8], mass=mass, center=[0, 0, 0])
    assert not weight_held(points, normals, mu, [2.1, 0.5], mass=mass, center=[0, 0, 0])


def test_fingers_that_all_push_from_one_side_never_hold_the_weight():
    points = np.array([[0.02, 0.0, 0.0], [0.02, 0.01, 0.0], [0.02, -0.01, 0.0]])
    normals = np.tile([-1.0, 0.0, 0.0], (3, 1))
    assert not weight_held(points, normals, 1.0, [10.0] * 3, mass=0.05, center=[0, 0, 0])


def test_held_weight_refuses_bad_input_naming_the_field():
    points, normals = _pinch()
    with pytest.raises(ValueError, match="max_forces"):
        weight_held(points, normals, 0.5, [1.0], mass=0.1, center=[0, 0, 0])
    with pytest.raises(ValueError, match="max_forces"):
        weight_held(points, normals, 0.5, [1.0, -1.0], mass=0.1, center=[0, 0, 0])
    with pytest.raises(ValueError, match="mass"):
        weight_held(points, normals, 0.5, [1.0, 1.0], mass=0.0, center=[0, 0, 0])
