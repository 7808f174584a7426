"""Arm joint trajectories for the approach, compensation and lift motions.

Smooth joint-space trajectories (cubic Hermite segments with zero velocity at the ends) between
configurations from :func:`adagrasp_drake.robot.arm_ik.solve_palm_pose`, and palm paths that stay on
a straight line (a lift, a shift by the estimated error) through inverse kinematics at waypoints.
The arm's implicit PD is stiff: commanding steps would saturate its motors, so every motion here
starts and ends at rest and keeps below a joint speed.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Context
from pydrake.trajectories import PiecewisePolynomial

from adagrasp_drake.robot.arm_ik import solve_palm_pose
from adagrasp_drake.robot.joints import ARM_JOINTS

MAX_JOINT_SPEED = 0.5
"""Peak joint speed of planned motions, rad/s (well inside the arm's limits)."""
MIN_DURATION = 0.2
"""Shortest motion, s."""


def motion_duration(q_start, q_goal, max_speed: float = MAX_JOINT_SPEED) -> float:
    """Duration (s) of a rest-to-rest cubic from ``q_start`` to ``q_goal`` (rad) whose peak joint
    speed (1.5 x the mean for a cubic) is ``max_speed`` (rad/s)."""
    if not np.isfinite(max_speed) or max_speed <= 0:
        raise ValueError(f"max_speed must be a finite number > 0 rad/s, got {max_speed!r}")
    step = np.max(np.abs(np.asarray(q_goal, float) - np.asarray(q_start, float)))
    return max(MIN_DURATION, 1.5 * step / max_speed)


def joint_trajectory(waypoints, t_start: float, *, max_speed: float = MAX_JOINT_SPEED,
                     min_duration: float = MIN_DURATION) -> PiecewisePolynomial:
    """A trajectory through joint-angle ``waypoints`` (K x 7, rad) starting at ``t_start`` (s),
    at rest at both ends.

    Two waypoints: one cubic Hermite timed by :func:`motion_duration`. More: a cubic spline with
    continuous second derivatives through all of them (the arm does not stop at each), its
    segments timed in proportion to their largest joint step. The motion lasts at least
    ``min_duration`` (s; at least :data:`MIN_DURATION`), which bounds the speed of a short
    Cartesian move that needs little joint motion. Raises ValueError for fewer than two waypoints
    or non-finite values.
    """
    q = np.atleast_2d(np.asarray(waypoints, dtype=float))
    if q.shape[0] < 2 or q.shape[1] != len(ARM_JOINTS) or not np.all(np.isfinite(q)):
        raise ValueError(f"waypoints must be at least 2 finite rows of {len(ARM_JOINTS)} joint "
                         f"angles, got shape {q.shape}")
    if not np.isfinite(min_duration) or min_duration < 0:
        raise ValueError(f"min_duration must be a finite number >= 0 s, got {min_duration!r}")
    shortest = max(MIN_DURATION, float(min_duration))
    zero = np.zeros(len(ARM_JOINTS))
    if len(q) == 2:
        times = [t_start, t_start + max(shortest, motion_duration(q[0], q[1], max_speed))]
        return PiecewisePolynomial.CubicHermite(times, q.T, np.column_stack([zero, zero]))
    steps = np.max(np.abs(np.diff(q, axis=0)), axis=1)
    total = max(shortest, 1.5 * steps.sum() / max_speed)
    durations = np.maximum(steps / max(steps.sum(), 1e-12) * total, shortest / len(steps))
    times = t_start + np.concatenate([[0.0], np.cumsum(durations)])
    return PiecewisePolynomial.CubicWithContinuousSecondDerivatives(times, q.T, zero, zero)


def straight_palm_waypoints(plant: MultibodyPlant, plant_context: Context, q_start: dict,
                            X_WP_goal: RigidTransform, *, step: float = 0.02) -> np.ndarray:
    """Arm waypoints (K x 7, rad) moving the palm on a straight line (orientation interpolated)
    from where ``q_start`` puts it to ``X_WP_goal``, at most ``step`` m apart. Each waypoint's
    IK starts from the previous one, so the posture changes continuously."""
    context = plant_context.Clone()
    for name, value in q_start.items():
        plant.GetJointByName(name).set_angle(context, value)
    X_start = plant.GetFrameByName("palm_flange").CalcPoseInWorld(context)
    distance = np.linalg.norm(X_WP_goal.translation() - X_start.translation())
    count = max(1, int(np.ceil(distance / step)))
    q_now = dict(q_start)
    rows = [[q_now[n] for n in ARM_JOINTS]]
    R0, R1 = X_start.rotation().ToQuaternion(), X_WP_goal.rotation().ToQuaternion()
    for k in range(1, count + 1):
        s = k / count
        X = RigidTransform(R0.slerp(s, R1),
                           (1 - s) * X_start.translation() + s * X_WP_goal.translation())
        q_now = solve_palm_pose(plant, context, X, seed=[q_now[n] for n in ARM_JOINTS])
        rows.append([q_now[n] for n in ARM_JOINTS])
    return np.array(rows)
