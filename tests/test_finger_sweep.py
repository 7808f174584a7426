"""Finger sweeps: the controller's path from the open hand, the capsules along it, and the
vectorised inverse kinematics behind them."""

import numpy as np
import pytest

from adagrasp_drake.grasp import finger_sweep
from adagrasp_drake.robot import hand
from adagrasp_drake.robot.approach import OPEN_JOINTS, OPEN_TIP
from adagrasp_drake.robot.finger_kinematics import FINGER, UnreachableError


def _reachable_point(q) -> np.ndarray:
    return FINGER.forward(np.asarray(q, float))


def test_the_vectorised_inverse_kinematics_agrees_with_the_closed_form():
    rng = np.random.default_rng(3)
    q = rng.uniform(FINGER.lower - 0.15, FINGER.upper + 0.15, size=(2000, 3))
    targets = np.array([FINGER.forward(x) for x in q]) + rng.normal(scale=0.002, size=(2000, 3))
    angles, ok = FINGER.inverse_many(targets)
    assert 0.2 < ok.mean() < 0.9
    for target, row, reachable in zip(targets, angles, ok):
        try:
            expected = FINGER.inverse(target)
        except UnreachableError:
            assert not reachable and np.isnan(row).all()
            continue
        assert reachable
        np.testing.assert_allclose(row, expected, atol=1e-9)


def test_the_lead_leg_is_linear_in_the_joints_and_the_line_straight_and_finely_sampled():
    q_start = np.array([0.05, 0.6, 0.5])
    start = _reachable_point(q_start)
    direction = np.array([1.0, 0.0, -0.3]) / np.linalg.norm([1.0, 0.0, -0.3])
    path = finger_sweep.sweep(start, direction, 0.010)
    assert not path.blocked
    np.testing.assert_allclose(path.q[0], OPEN_JOINTS, atol=1e-12)
    lead = path.q[:path.lead + 1]
    steps = np.diff(lead, axis=0)
    np.testing.assert_allclose(steps, np.broadcast_to(steps[0], steps.shape), atol=1e-12)
    np.testing.assert_allclose(path.tips[path.lead], start, atol=1e-9)
    line = path.tips[path.lead:] - start
    along = line @ direction
    np.testing.assert_allclose(line, along[:, None] * direction, atol=1e-9)
    assert along[-1] == pytest.approx(0.010, abs=1e-12)
    assert np.all(np.linalg.norm(np.diff(path.tips, axis=0), axis=1)
                  <= finger_sweep.SWEEP_STEP * 1.05)
    np.testing.assert_allclose(path.tips, FINGER.joint_points(path.q)[:, 3], atol=1e-12)


def test_a_line_that_leaves_the_workspace_is_cut_at_its_last_reachable_sample():
    start = _reachable_point([0.0, 0.8, 0.6])
    outward = start / np.linalg.norm(start)  # straight away from the base: past full stretch
    path = finger_sweep.sweep(start, outward, 0.080)
    assert path.blocked
    reach = np.linalg.norm(path.tips[-1])
    assert np.linalg.norm(_reachable_point([0.0, 0.0, 0.0])) - 0.001 < reach
    assert reach <= np.linalg.norm(_reachable_point([0.0, 0.0, 0.0])) + 1e-9


def test_an_open_tip_already_on_the_line_goes_straight_along_it():
    direction = FINGER.jacobian(np.array(OPEN_JOINTS))[:, 2]  # the middle joint's flexion
    direction /= np.linalg.norm(direction)
    path = finger_sweep.sweep(OPEN_TIP - 0.005 * direction, direction, 0.010)
    assert not path.blocked
    assert path.lead == 0
    np.testing.assert_allclose(path.tips[0], OPEN_TIP, atol=1e-9)
    assert (path.tips[-1] - OPEN_TIP) @ direction == pytest.approx(0.005, abs=1e-9)


def test_the_capsule_spines_run_between_the_joint_points():
    q = np.array([[0.1, 0.4, 0.3], [0.0, 0.0, 0.0]])
    points = finger_sweep.capsule_points(q)
    joints = FINGER.joint_points(q)
    assert points.shape == (2, len(finger_sweep.RADII), 3)
    assert finger_sweep.RADII[finger_sweep.IS_TIP] == pytest.approx(hand.FINGERTIP_RADIUS)
    assert finger_sweep.RADII[~finger_sweep.IS_TIP] == pytest.approx(hand.LINK_RADIUS)
    np.testing.assert_allclose(points[:, 0], joints[:, 0], atol=1e-12)
    np.testing.assert_allclose(points[:, -1], joints[:, 3], atol=1e-12)  # the fingertip centre
    tip = points[:, finger_sweep.IS_TIP]
    np.testing.assert_allclose(tip[:, 0], joints[:, 2], atol=1e-12)
    assert np.all(np.linalg.norm(np.diff(points, axis=1), axis=2) <= finger_sweep.SPINE_SPACING
                  + 1e-12)
    np.testing.assert_allclose(finger_sweep.open_hand_points(),
                               finger_sweep.capsule_points(np.array([OPEN_JOINTS]))[0])
