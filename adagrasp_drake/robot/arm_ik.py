"""Arm inverse kinematics for palm poses, with Drake's ``InverseKinematics``.

Only the seven arm joints are decision variables; every other joint (fingers, the object's free
body) is held at its value in the given context. Joint limits are enforced.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.plant import MultibodyPlant
from pydrake.solvers import Solve
from pydrake.systems.framework import Context

from adagrasp_drake.robot.joints import ARM_JOINTS

DEFAULT_ARM_SEED = (0.0, 0.5, 0.0, -1.6, 0.0, 1.0, 0.0)
"""An elbow-up posture with the flange pointing down in front of the arm, rad."""
FALLBACK_SEEDS = (
    (0.0, 0.8, 0.0, -1.0, 0.0, 0.6, 0.0),
    (0.0, 0.5, 0.0, -1.6, 0.0, 1.0, 1.57),
    (0.0, 0.5, 0.0, -1.6, 0.0, 1.0, -1.57),
    (0.0, 1.0, 0.0, -1.2, 0.0, -0.6, 0.0),
    (0.0, 0.3, 0.0, -2.0, 0.0, 0.2, 0.0),
    (0.0, 1.2, 0.0, -0.4, 0.0, 1.2, 0.0),
)
"""Further start postures, tried in turn when SNOPT finds no solution from the first, rad."""


class ArmIKError(RuntimeError):
    """No arm configuration within the joint limits reaches the palm pose."""


def solve_palm_pose(plant: MultibodyPlant, plant_context: Context, X_WP: RigidTransform, *,
                    palm_frame: str = "palm_flange", seed=DEFAULT_ARM_SEED,
                    position_tolerance: float = 1e-5, angle_tolerance: float = 1e-4) -> dict:
    """Arm joint angles (rad, by joint name) that put ``palm_frame`` at ``X_WP``.

    Tolerances in m and rad. The problem is solved first with 100x looser tolerances, then again
    from that solution with the requested ones (SNOPT starting far away fails on tight boxes).
    A small cost keeps the posture near ``seed``; when no solution is found from ``seed``, the
    :data:`FALLBACK_SEEDS` are tried in order (deterministic). Raises :class:`ArmIKError` if none
    gives one.
    """
    failures = []
    for start in (seed, *FALLBACK_SEEDS):
        try:
            return _solve_from(plant, plant_context, X_WP, palm_frame, start,
                               position_tolerance, angle_tolerance)
        except ArmIKError as error:
            failures.append(str(error))
    raise ArmIKError(f"{failures[0]}; also from {len(FALLBACK_SEEDS)} other start postures")


def _solve_from(plant, plant_context, X_WP, palm_frame, seed, position_tolerance,
                angle_tolerance) -> dict:
    """:func:`solve_palm_pose` from one start posture."""
    q_now = plant.GetPositions(plant_context)
    arm_indices = [plant.GetJointByName(n).position_start() for n in ARM_JOINTS]
    q_guess = q_now.copy()
    q_guess[arm_indices] = seed
    for scale in (100.0, 1.0):
        ik = InverseKinematics(plant, plant_context, with_joint_limits=True)
        q = ik.q()
        frame = plant.GetFrameByName(palm_frame)
        slack = scale * position_tolerance
        ik.AddPositionConstraint(frame, np.zeros(3), plant.world_frame(),
                                 X_WP.translation() - slack, X_WP.translation() + slack)
        ik.AddOrientationConstraint(frame, RotationMatrix(), plant.world_frame(), X_WP.rotation(),
                                    scale * angle_tolerance)
        fixed = np.setdiff1d(np.arange(plant.num_positions()), arm_indices)
        ik.prog().AddBoundingBoxConstraint(q_now[fixed], q_now[fixed], q[fixed])
        ik.prog().AddQuadraticErrorCost(1e-3 * np.eye(len(arm_indices)), np.asarray(seed),
                                        q[arm_indices])
        result = Solve(ik.prog(), q_guess)
        if not result.is_success():
            raise ArmIKError(
                f"no arm configuration puts {palm_frame} at p_W = "
                f"{np.round(X_WP.translation(), 4).tolist()} m ({result.get_solver_id().name()} "
                f"failed: {result.get_solution_result()})"
            )
        q_guess = result.GetSolution(q)
    return {name: float(q_guess[i]) for name, i in zip(ARM_JOINTS, arm_indices)}


def palm_over_object(X_WO: RigidTransform, object_height: float, *,
                     clearance: float = 0.25, grasp_centre_x: float = 0.05) -> RigidTransform:
    """A palm pose above the object, fingers pointing down, thumb side towards +x_W.

    The palm point ``(grasp_centre_x, 0, 0)`` (between thumb and fingers) sits on the object's
    vertical axis, ``clearance`` above its top (m).
    """
    R_WP = RotationMatrix.MakeXRotation(np.pi)
    top = X_WO.translation() + np.array([0.0, 0.0, object_height + clearance])
    return RigidTransform(R_WP, top - R_WP.multiply(np.array([grasp_centre_x, 0.0, 0.0])))


def palm_reachability(plant: MultibodyPlant, plant_context: Context, X_WO_nominal: RigidTransform,
                      *, approach_height: float = 0.0, margin: float = 0.0):
    """A predicate on palm poses ``X_OP`` in the object frame: can the arm put the palm there for
    the object at ``X_WO_nominal``, ``approach_height`` (m) straight above it (where a trial's
    approach starts), and at the palm pose shifted by ``margin`` (m) along ±x and ±y of the world
    (where an arm compensation for an object that far off takes it)? (For
    :func:`adagrasp_drake.grasp.planning.plan_grasp`.)"""
    shifts = [np.zeros(3), np.array([0.0, 0.0, approach_height])]
    if margin > 0:
        shifts += [sign * margin * axis for axis in np.eye(3)[:2] for sign in (1.0, -1.0)]

    def reachable(X_OP: RigidTransform) -> bool:
        X_WP = X_WO_nominal.multiply(X_OP)
        try:
            for shift in shifts:
                solve_palm_pose(plant, plant_context,
                                RigidTransform(X_WP.rotation(), X_WP.translation() + shift))
        except ArmIKError:
            return False
        return True
    return reachable
