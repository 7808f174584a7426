"""Kinematic grasp simulation: plan reproduction, exact ray contacts, misses, interference and
finger compensation."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.math import RigidTransform

from adagrasp_drake import objects

from adagrasp_drake.robot import hand
from adagrasp_drake.grasp.kinematic_grasp import (
    OVERTRAVEL, GraspSimulator, simulate_grasp)
from adagrasp_drake.robot.finger_kinematics import FINGER, reachable_many
from adagrasp_drake.grasp.planning import planned_grasp
from adagrasp_drake.objects.pose import PoseError

SPHERE = "sphere_d72"


def _sphere():
    return objects.get(SPHERE), planned_grasp(SPHERE)


def _ray_sphere(origin, direction, centre, radius):
    """Smallest t >= 0 with |origin + t direction - centre| = radius (unit direction), or None."""
    m = origin - centre
    b = m @ direction
    disc = b * b - (m @ m - radius * radius)
    if disc < 0:
        return None
    t = -b - math.sqrt(disc)
    return t if t >= 0 else None


def _away_shift(finger_plan, distance):
    """A table-plane shift of ``distance`` m that moves the object away from the finger."""
    d_xy = np.array([finger_plan.d[0], finger_plan.d[1]])
    d_xy /= np.linalg.norm(d_xy)
    return PoseError(distance * d_xy[0], distance * d_xy[1])


def _tip_in_base(plan, finger, tip_N):
    X_NB = plan.X_OP.multiply(hand.FINGER_BASES[finger])
    return X_NB.inverse().multiply(np.asarray(tip_N))


@pytest.mark.parametrize("name", [SPHERE, "cuboid_40x60x200", "cylinder_d40_h200"])
def test_direct_grasp_at_zero_error_reproduces_the_plan(name):
    obj, plan = objects.get(name), planned_grasp(name)
    grasp = simulate_grasp(obj, plan, PoseError())
    assert grasp.region == "fc" and grasp.missed == () and grasp.replanned == ()
    for finger, contact in zip(plan.fingers, grasp.contacts):
        np.testing.assert_allclose(contact.point, finger.E, atol=1e-12)
        np.testing.assert_allclose(contact.normal, finger.d, atol=1e-12)
        np.testing.assert_allclose(contact.tip_N, finger.tip_at_contact, atol=1e-12)
    assert grasp.dq == pytest.approx(plan.dq, abs=1e-9)


def test_a_shift_away_from_a_finger_moves_its_contact_along_its_ray_to_the_exact_hit():
    obj, plan = _sphere()
    checked = 0
    for k, finger in enumerate(plan.fingers):
        for distance in (0.001, 0.002, 0.004):
            error = _away_shift(finger, distance)
            contact = simulate_grasp(obj, plan, error).contacts[k]
            if contact is None:
                continue
            centre_N = np.array([error.dx, error.dy, obj.radius])
            t = _ray_sphere(finger.I, finger.d, centre_N, obj.radius)
            s = np.linalg.norm(finger.E - finger.I)
            assert s < t <= s + OVERTRAVEL  # the object moved away: beyond E, within the travel
            hit_O = finger.I + t * finger.d - np.array([error.dx, error.dy, 0.0])
            np.testing.assert_allclose(contact.point, hit_O, atol=1e-12)
            centre_O = np.array([0.0, 0.0, obj.radius])
            np.testing.assert_allclose(contact.normal, (centre_O - hit_O) / obj.radius, atol=1e-12)
            np.testing.assert_allclose(contact.tip_N, finger.tip_at_contact + (t - s) * finger.d,
                                       atol=1e-12)
            checked += 1
    assert checked > 0, "no finger kept its contact when the sphere moved away from it"


def test_a_finger_that_runs_out_of_its_workspace_misses():
    obj, plan = _sphere()
    found = False
    for k, finger in enumerate(plan.fingers):
        for distance in (0.001, 0.003, 0.006, 0.010):
            error = _away_shift(finger, distance)
            grasp = simulate_grasp(obj, plan, error)
            centre_N = np.array([error.dx, error.dy, obj.radius])
            t = _ray_sphere(finger.I, finger.d, centre_N, obj.radius)
            s = np.linalg.norm(finger.E - finger.I)
            if t is None or t > s + OVERTRAVEL:
                continue
            tip_N = finger.tip_at_contact + (t - s) * finger.d
            if FINGER.is_reachable(_tip_in_base(plan, finger.finger, tip_N)):
                continue
            assert grasp.contacts[k] is None and finger.finger in grasp.missed
            assert grasp.miss_reasons[grasp.missed.index(finger.finger)] == "out of reach"
            assert grasp.region != "fc"
            found = True
    assert found, "no shift up to 10 mm took a finger out of its workspace"


def test_a_finger_whose_line_meets_nothing_within_the_overtravel_misses():
    obj, plan = _sphere()
    finger = plan.fingers[0]
    grasp = simulate_grasp(obj, plan, _away_shift(finger, 0.045))
    assert grasp.contacts[0] is None
    assert grasp.miss_reasons[grasp.missed.index(finger.finger)] == "no hit"


def test_the_object_shifted_into_the_palm_is_out():
    obj, plan = _sphere()
    # The palm alone, its box 10 mm beside the sphere along +x (palm frame = object axes).
    centre, size = hand.PALM_BOX
    x0 = obj.radius + size[0] / 2 - centre[0] + 0.010
    palm_only = dataclasses.replace(plan, X_OP=RigidTransform([x0, 0.0, 0.0]), fingers=())
    assert simulate_grasp(obj, palm_only, PoseError()).region == "grasp"
    assert simulate_grasp(obj, palm_only, PoseError(-0.020, 0.0)).region == "grasp"
    assert simulate_grasp(obj, palm_only, PoseError(0.012, 0.0)).region == "out"
    assert simulate_grasp(obj, palm_only, PoseError(0.020, 0.005)).region == "out"


def test_an_object_shifted_onto_a_fingertip_start_is_out_unless_the_finger_follows_it():
    obj, plan = _sphere()
    finger = plan.fingers[0]
    s = np.linalg.norm(finger.E - finger.I)
    toward = _away_shift(finger, -(s + 0.005))
    assert simulate_grasp(obj, plan, toward).region == "out"
    assert simulate_grasp(obj, plan, toward, estimate=toward).region != "out"


def _errors_without_replanning(simulator, rotating):
    angles = (0.0,) if rotating else (0.0, 0.02, -0.02)
    for radius in (0.0005, 0.001, 0.002, 0.003, 0.005):
        for direction in np.radians(np.arange(0.0, 360.0, 15.0)):
            for dtheta in angles:
                error = PoseError(radius * math.cos(direction), radius * math.sin(direction),
                                  dtheta)
                if not simulator.compensated_lines(error)[1]:
                    yield error


@pytest.mark.parametrize("name", [SPHERE, "cylinder_d40_h200", "cuboid_40x60x200"])
def test_compensation_with_the_true_error_reproduces_the_plan_moved_with_the_object(name):
    obj, plan = objects.get(name), planned_grasp(name)
    simulator = GraspSimulator(obj, plan)
    errors = list(_errors_without_replanning(simulator, obj.rotating))
    assert errors, "every small error needed a replanned finger"
    for error in errors[:3]:
        grasp = simulator.simulate(error, estimate=error)
        assert grasp.missed == () and grasp.replanned == ()
        X_NO = error.transform()
        for finger, contact in zip(plan.fingers, grasp.contacts):
            # in the true frame the plan's own contacts; in the nominal frame moved with the object
            np.testing.assert_allclose(contact.point, finger.E, atol=1e-12)
            np.testing.assert_allclose(contact.normal, finger.d, atol=1e-12)
            np.testing.assert_allclose(X_NO.multiply(contact.point), X_NO.multiply(finger.E),
                                       atol=1e-12)
        assert grasp.dq == pytest.approx(plan.dq, abs=1e-9)


def test_a_replanned_target_is_the_nearest_reachable_surface_point():
    obj, plan = _sphere()
    simulator = GraspSimulator(obj, plan)
    error = PoseError(0.010, 0.005)
    grasp = simulator.simulate(error, estimate=error)
    assert grasp.replanned
    k = plan.finger_names.index(grasp.replanned[0])
    line = simulator.nearest_reachable_line(k, error)
    assert line is not None
    # Brute force: a dense set of sphere surface points (object frame) with a reachable tip
    # centre and start, carried to the estimated pose.
    n = 40000
    i = np.arange(n) + 0.5
    polar, azimuth = np.arccos(1 - 2 * i / n), math.pi * (1 + 5 ** 0.5) * i
    normals = np.column_stack([np.sin(polar) * np.cos(azimuth), np.sin(polar) * np.sin(azimuth),
                               np.cos(polar)])
    points = np.array([0.0, 0.0, obj.radius]) + obj.radius * normals
    E = plan.fingers[k].E
    near = np.linalg.norm(points - E, axis=1) < 0.035
    points, normals = points[near], normals[near]
    X_NO = error.transform()
    r, s = hand.FINGERTIP_RADIUS, np.linalg.norm(plan.fingers[k].E - plan.fingers[k].I)
    ok = [FINGER.is_reachable(_tip_in_base(plan, plan.fingers[k].finger, X_NO.multiply(p + r * m)))
          and FINGER.is_reachable(_tip_in_base(plan, plan.fingers[k].finger,
                                               X_NO.multiply(p + (r + s) * m)))
          for p, m in zip(points, normals)]
    best = np.linalg.norm(points[np.array(ok)] - E, axis=1).min()
    found_O = X_NO.inverse().multiply(line.E)
    assert abs(obj.signed_distance(found_O)) < 1e-12
    assert FINGER.is_reachable(_tip_in_base(plan, plan.fingers[k].finger, line.tip))
    assert np.linalg.norm(found_O - E) <= best + 0.0005


def test_the_vectorised_workspace_test_agrees_with_the_finger_kinematics():
    rng = np.random.default_rng(7)
    q = rng.uniform(FINGER.lower - 0.2, FINGER.upper + 0.2, size=(3000, 3))
    targets = np.array([FINGER.forward(x) for x in q]) + rng.normal(scale=0.002, size=(3000, 3))
    expected = np.array([FINGER.is_reachable(p) for p in targets])
    assert 0.1 < expected.mean() < 0.9
    # exact: within 1e-3 rad or 1e-6 m of a limit reachable_many calls is_reachable itself, and
    # elsewhere those margins far exceed its table's error, so the booleans agree on any CPU
    np.testing.assert_array_equal(reachable_many(targets), expected)


def test_bad_arguments_are_refused_with_the_field_named():
    obj, plan = _sphere()
    with pytest.raises(ValueError, match="not for the object"):
        simulate_grasp(objects.get("sphere_d50"), plan, PoseError())
    with pytest.raises(ValueError, match="overtravel"):
        simulate_grasp(obj, plan, PoseError(), overtravel=-0.01)
    with pytest.raises(ValueError, match=r"error\.dx"):
        simulate_grasp(obj, plan, PoseError(math.nan, 0.0))
    with pytest.raises(ValueError, match="estimate"):
        simulate_grasp(obj, plan, PoseError(), estimate=(0.0, 0.0, 0.0))
