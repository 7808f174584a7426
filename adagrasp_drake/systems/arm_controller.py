"""ArmController: follow the joint trajectory the supervisor sends, through the arm's position loop.

The ``goal`` input holds an :class:`~adagrasp_drake.control.messages.ArmGoal` (an id and
joint-angle waypoints). When a goal with a new id arrives, the next periodic update starts a
trajectory (:func:`adagrasp_drake.robot.arm_motion.joint_trajectory`) from where the arm is
commanded to be at that instant to the goal's last waypoint, at rest at both ends. The output is
the desired arm state ``[q_d; v_d]`` for ``plant.get_desired_state_input_port(arm)``: the
trajectory and its derivative at the context's time, or the last commanded position when no
motion is under way. ``done`` is 1 once the current
trajectory has ended, ``goal_id`` the id of the goal it serves (0 before the first).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, Context, LeafSystem, State
from pydrake.trajectories import PiecewisePolynomial

from adagrasp_drake.control.messages import ArmGoal
from adagrasp_drake.robot.arm_motion import joint_trajectory
from adagrasp_drake.robot.joints import ARM_JOINTS


@dataclass(frozen=True)
class _Motion:
    """The current motion: the goal it serves, and its trajectory (None: hold ``q_hold``)."""

    goal_id: int
    q_hold: np.ndarray
    trajectory: PiecewisePolynomial | None = None

    def position(self, t: float) -> np.ndarray:
        if self.trajectory is None:
            return self.q_hold
        t = min(max(t, self.trajectory.start_time()), self.trajectory.end_time())
        return self.trajectory.value(t).reshape(-1)

    def velocity(self, t: float) -> np.ndarray:
        if self.trajectory is None or not (self.trajectory.start_time() <= t
                                           < self.trajectory.end_time()):
            return np.zeros_like(self.q_hold)
        return self.trajectory.EvalDerivative(t, 1).reshape(-1)

    def done(self, t: float) -> bool:
        return self.trajectory is None or t >= self.trajectory.end_time()

    def __deepcopy__(self, memo) -> _Motion:
        return self  # immutable: Drake's state copies need not duplicate it


class ArmController(LeafSystem):
    """Trajectory follower for the arm (see the module docstring).

    ``q_initial`` (one angle per arm joint, rad) is held until the first goal. Inputs: ``goal``
    (abstract ArmGoal; ``ArmGoal()`` asks for no motion). Outputs: ``desired_state`` ([q; v]),
    ``done`` (1), ``goal_id`` (1).
    """

    def __init__(self, q_initial, *, period: float = 0.01):
        super().__init__()
        q0 = np.asarray(q_initial, dtype=float)
        if q0.shape != (len(ARM_JOINTS),) or not np.all(np.isfinite(q0)):
            raise ValueError(f"q_initial must be {len(ARM_JOINTS)} finite joint angles (rad)")
        if not np.isfinite(period) or period <= 0:
            raise ValueError(f"arm controller period must be > 0 s, got {period!r}")
        self._goal_port = self.DeclareAbstractInputPort("goal", AbstractValue.Make(ArmGoal()))
        self._motion = self.DeclareAbstractState(AbstractValue.Make(_Motion(0, q0)))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        ticket = {self.abstract_state_ticket(self._motion), self.time_ticket()}
        self.DeclareVectorOutputPort("desired_state", 2 * len(ARM_JOINTS), self._calc_desired,
                                     prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("done", 1, self._calc_done, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort(
            "goal_id", 1, lambda context, out: out.SetAtIndex(0, self._held(context).goal_id),
            prerequisites_of_calc={self.abstract_state_ticket(self._motion)})

    def _held(self, context: Context) -> _Motion:
        return context.get_abstract_state(self._motion).get_value()

    def _update(self, context: Context, state: State) -> None:
        goal = self._goal_port.Eval(context)
        motion = self._held(context)
        if goal.goal_id <= motion.goal_id:
            return
        t = context.get_time()
        trajectory = joint_trajectory(np.vstack([motion.position(t), goal.waypoints]), t,
                                      max_speed=goal.max_speed, min_duration=goal.min_duration)
        state.get_mutable_abstract_state(self._motion).set_value(
            _Motion(goal.goal_id, goal.waypoints[-1], trajectory))

    def _calc_desired(self, context: Context, out: BasicVector) -> None:
        motion, t = self._held(context), context.get_time()
        out.SetFromVector(np.concatenate([motion.position(t), motion.velocity(t)]))

    def _calc_done(self, context: Context, out: BasicVector) -> None:
        out.SetAtIndex(0, 1.0 if self._held(context).done(context.get_time()) else 0.0)
