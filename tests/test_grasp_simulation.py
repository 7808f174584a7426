"""Kinematic grasp simulation: the controller's sweeps from the open hand, contacts on the true
surface, misses, interference, the commanded forces' hold, and finger compensation."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.math import RigidTransform

from adagrasp_drake import objects

from adagrasp_drake.grasp import finger_sweep
from adagrasp_drake.robot import hand
from adagrasp_drake.grasp.kinematic_grasp import GraspSimulator, simulate_grasp
from adagrasp_drake.robot.finger_kinematics import FINGER, reachable_many
from adagrasp_drake.grasp.planning import planned_grasp
from adagrasp_drake.objects.pose import PoseError

SPHERE = "sphere_d72"
NAMES = [o.name for o in objects.catalog()]


def _sphere():
    return objects.get(SPHERE), planned_grasp(SPHERE)


def _away_shift(finger_plan, distance):
    """A table-plane shift of ``distance`` m that moves the object away from the finger."""
    d_xy = np.array([finger_plan.d[0], finger_plan.d[1]])
    d_xy /= np.linalg.norm(d_xy)
    return PoseError(distance * d_xy[0], distance * d_xy[1])


def _random_shifts(seed: int, low: float, high: float, count: int):
    """``count`` table-plane shifts of length uniform in [low, high] m, direction uniform."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        length, angle = rng.uniform(low, high), rng.uniform(0.0, 2.0 * math.pi)
        yield PoseError(length * math.cos(angle), length * math.sin(angle))


def _tip_in_base(plan, finger, tip_N):
    X_NB = plan.X_OP.multiply(hand.FINGER_BASES[finger])
    return X_NB.inverse().multiply(np.asarray(tip_N))


@pytest.mark.parametrize("name", NAMES)
def test_every_plan_at_zero_error_touches_with_every_finger_near_its_planned_contact(name):
    obj, plan = objects.get(name), planned_grasp(name)
    grasp = simulate_grasp(obj, plan, PoseError())
    assert grasp.region == "fc" and grasp.missed == () and grasp.replanned == ()
    for finger, contact in zip(plan.fingers, grasp.contacts):
        # the fingertip capsule touches at or a little before the planned contact, not past it
        assert np.linalg.norm(contact.point - finger.E) < 0.005
        assert contact.normal @ finger.d > math.cos(math.radians(20.0))
        along = (contact.tip_N - finger.tip_at_contact) @ finger.d
        assert -0.006 < along <= finger_sweep.SWEEP_STEP + 1e-9


def test_contacts_lie_on_the_true_surface_with_its_normal_where_the_fingertip_first_meets_it():
    obj, plan = _sphere()
    simulator = GraspSimulator(obj, plan)
    checked = 0
    for error in _random_shifts(5, 0.0, 0.015, 40):
        centre_N = np.array([error.dx, error.dy, obj.radius])
        for contact in simulator.simulate(error).contacts:
            if contact is None:
                continue
            centre_O = np.array([0.0, 0.0, obj.radius])
            assert np.linalg.norm(contact.point - centre_O) == pytest.approx(obj.radius, abs=1e-9)
            np.testing.assert_allclose(contact.normal, (centre_O - contact.point) / obj.radius,
                                       atol=1e-9)
            # the fingertip sphere (its spine's end) is at most one sample into the object
            gap = np.linalg.norm(contact.tip_N - centre_N) - obj.radius - hand.FINGERTIP_RADIUS
            assert -finger_sweep.SWEEP_STEP - 1e-9 <= gap or contact.normal[2] < -0.2
            checked += 1
    assert checked > 100


def test_a_shift_away_from_a_finger_carries_its_touch_further_along_its_line():
    obj, plan = _sphere()
    moved = 0
    for k, finger in enumerate(plan.fingers):
        base = simulate_grasp(obj, plan, PoseError()).contacts[k]
        for distance in (0.002, 0.004):
            contact = simulate_grasp(obj, plan, _away_shift(finger, distance)).contacts[k]
            if contact is None:
                continue
            advance = (contact.tip_N - base.tip_N) @ finger.d
            d_xy = np.hypot(finger.d[0], finger.d[1])
            assert 0.3 * distance * d_xy < advance < 2.0 * distance + finger_sweep.SWEEP_STEP
            moved += 1
    assert moved > 0, "no finger kept its contact when the sphere moved away from it"


def test_a_finger_stopped_by_its_workspace_or_its_travel_misses_and_says_which():
    obj, plan = _sphere()
    reasons = set()
    for k, finger in enumerate(plan.fingers):
        for distance in (0.005, 0.010, 0.020, 0.045):
            grasp = simulate_grasp(obj, plan, _away_shift(finger, distance))
            if grasp.contacts[k] is not None:
                continue
            reason = grasp.miss_reasons[grasp.missed.index(finger.finger)]
            R, p = GraspSimulator(obj, plan)._X_BN[k]
            start = R @ (finger.tip_at_contact - np.linalg.norm(finger.E - finger.I) * finger.d) + p
            path = finger_sweep.sweep(start, R @ finger.d, np.linalg.norm(finger.E - finger.I)
                                      + GraspSimulator(obj, plan).overtravel)
            assert reason == ("out of reach" if path.blocked else "no hit")
            reasons.add(reason)
    assert reasons == {"out of reach", "no hit"}


def test_fewer_than_two_fingers_touching_or_the_palm_in_the_object_is_out():
    obj, plan = _sphere()
    # The palm alone, its box 10 mm beside the sphere along +x (palm frame = object axes).
    centre, size = hand.PALM_BOX
    x0 = obj.radius + size[0] / 2 - centre[0] + 0.010
    palm_only = dataclasses.replace(plan, X_OP=RigidTransform([x0, 0.0, 0.0]), fingers=())
    simulator = GraspSimulator(obj, palm_only)
    assert simulator.simulate(PoseError()).region == "out"  # no finger touches
    assert not simulator.descent_interferes(PoseError(-0.020, 0.0))
    assert simulator.descent_interferes(PoseError(0.012, 0.0))
    assert simulator.descent_interferes(PoseError(0.020, 0.005))


def test_a_link_that_meets_the_object_before_its_fingertip_makes_the_grasp_out():
    obj, plan = objects.get("cylinder_d40_h200"), planned_grasp("cylinder_d40_h200")
    simulator = GraspSimulator(obj, plan)
    found = 0
    for error in _random_shifts(2, 0.005, 0.025, 200):
        grasp = simulator.simulate(error)
        if "link" not in grasp.miss_reasons:
            continue
        assert grasp.region == "out"
        k = plan.finger_names.index(grasp.missed[grasp.miss_reasons.index("link")])
        # brute force on the finger's own path: a link point within its radius of the object
        # at a sample no later than the first at which a fingertip point is within its own
        points, _, _ = simulator._planned_sweeps[k]
        p_O = points - [error.dx, error.dy, 0.0]
        gap = obj.signed_distance(p_O.reshape(-1, 3)).reshape(p_O.shape[:2]) - finger_sweep.RADII
        tip_first = np.flatnonzero((gap[:, finger_sweep.IS_TIP] <= 0).any(axis=1))
        link_first = np.flatnonzero((gap[:, ~finger_sweep.IS_TIP] <= 0).any(axis=1))
        assert len(link_first) and (not len(tip_first) or link_first[0] <= tip_first[0])
        found += 1
    assert found >= 3


def test_contacts_in_force_closure_whose_commanded_forces_cannot_hold_the_weight_are_no_fc():
    obj, plan = _sphere()
    light = simulate_grasp(obj, plan, PoseError())
    heavy_obj = dataclasses.replace(obj, density=obj.density * 200.0)  # about 40 kg
    heavy = simulate_grasp(heavy_obj, plan, PoseError())
    assert light.region == "fc"
    assert heavy.dq == pytest.approx(light.dq, abs=1e-9) and heavy.dq < 0.0
    assert heavy.region == "grasp"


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
def test_compensation_with_the_true_error_touches_near_the_plans_contacts_moved_with_the_object(
        name):
    obj, plan = objects.get(name), planned_grasp(name)
    simulator = GraspSimulator(obj, plan)
    errors = list(_errors_without_replanning(simulator, obj.rotating))
    assert errors, "every small error needed a replanned finger"
    for error in errors[:3]:
        grasp = simulator.simulate(error, estimate=error)
        assert grasp.region == "fc" and grasp.missed == () and grasp.replanned == ()
        for finger, contact in zip(plan.fingers, grasp.contacts):
            # in the true frame near the plan's own contacts (the lines moved with the object;
            # the fingers still start from the open hand, which did not)
            assert np.linalg.norm(contact.point - finger.E) < 0.005
            assert contact.normal @ finger.d > math.cos(math.radians(20.0))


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
    with pytest.raises(ValueError, match="refined_overtravel"):
        GraspSimulator(obj, plan, refined_overtravel=math.nan)
    with pytest.raises(ValueError, match="descent"):
        GraspSimulator(obj, plan, descent=-0.001)
    with pytest.raises(ValueError, match=r"error\.dx"):
        simulate_grasp(obj, plan, PoseError(math.nan, 0.0))
    with pytest.raises(ValueError, match="estimate"):
        simulate_grasp(obj, plan, PoseError(), estimate=(0.0, 0.0, 0.0))
