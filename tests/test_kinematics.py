"""Finger kinematics against the plant's own kinematics and against themselves."""

import math

import numpy as np
import pytest

from adagrasp_drake.robot import hand
from adagrasp_drake.robot.finger_kinematics import FINGER, FingerKinematics, UnreachableError


def _random_q(rng, n):
    return rng.uniform(FINGER.lower, FINGER.upper, size=(n, 3))


def test_forward_kinematics_matches_the_plant_for_every_finger(hand_plant):
    plant, context = hand_plant
    rng = np.random.default_rng(1)
    worst = 0.0
    for finger in hand.FINGERS:
        names = hand.FingerNames(finger)
        base = plant.GetFrameByName(names.base_frame)
        tip = plant.GetFrameByName(names.tip_frame)
        for q in _random_q(rng, 25):
            for joint, angle in zip(names.joints, (q[0], q[1], q[2], q[2])):
                plant.GetJointByName(joint).set_angle(context, angle)
            p_plant = plant.CalcRelativeTransform(context, base, tip).translation()
            worst = max(worst, np.max(np.abs(p_plant - FINGER.forward(q))))
    assert worst < 1e-9


def test_stretched_finger_reaches_105_mm_along_its_axis():
    p = FINGER.forward([0.0, 0.0, 0.0])
    assert p == pytest.approx([0.0, 0.0, 0.105], abs=1e-12)


def test_inverse_kinematics_round_trips_random_reachable_points():
    rng = np.random.default_rng(2)
    for q in _random_q(rng, 500):
        p = FINGER.forward(q)
        q_back = FINGER.inverse(p)
        assert np.max(np.abs(q_back - q)) < 1e-9
        assert np.max(np.abs(FINGER.forward(q_back) - p)) < 1e-9


def test_jacobian_matches_central_finite_differences():
    rng = np.random.default_rng(3)
    h = 1e-6
    for q in _random_q(rng, 50):
        J = FINGER.jacobian(q)
        J_fd = np.column_stack([
            (FINGER.forward(q + h * e) - FINGER.forward(q - h * e)) / (2 * h) for e in np.eye(3)
        ])
        assert np.max(np.abs(J - J_fd)) < 1e-8


def test_target_beyond_the_stretched_finger_is_reported_unreachable():
    with pytest.raises(UnreachableError, match="reachable distances are"):
        FINGER.inverse([0.0, 0.0, 0.110])
    assert not FINGER.is_reachable([0.0, 0.0, 0.110])


def test_target_needing_hyperextension_names_the_proximal_joint():
    # In the flexion plane but behind the finger axis (towards -x): proximal angle < 0.
    p = FingerKinematics().forward([0.0, 0.0, 0.5])
    behind = np.array([-abs(p[0]), p[1], p[2]])
    with pytest.raises(UnreachableError, match="proximal joint"):
        FINGER.inverse(behind)


def test_target_outside_the_abduction_range_names_the_abduction_joint():
    p = FINGER.forward([0.0, 0.3, 0.3])
    side = np.array([p[0], -p[2] * math.sin(math.radians(25)), p[2] * math.cos(math.radians(25))])
    with pytest.raises(UnreachableError, match="abduction joint"):
        FINGER.inverse(side)


def test_non_finite_target_is_a_value_error():
    with pytest.raises(ValueError, match="p_B"):
        FINGER.inverse([0.0, float("nan"), 0.1])


def test_joint_points_end_at_forward_kinematics_and_keep_the_link_lengths():
    rng = np.random.default_rng(4)
    q = _random_q(rng, 30)
    points = FINGER.joint_points(q)
    assert points.shape == (30, 4, 3)
    # m: the same tip centre up to rounding (np.sin/np.cos vectorised vs math.sin/math.cos in
    # forward: NumPy's SIMD trig may differ from libm by a few ulp on another CPU)
    assert np.max(np.abs(points[:, 3] - np.array([FINGER.forward(x) for x in q]))) < 1e-12
    lengths = np.linalg.norm(np.diff(points, axis=1), axis=2)
    assert lengths == pytest.approx(np.tile([FINGER.l1, FINGER.l2, FINGER.l3], (30, 1)))
