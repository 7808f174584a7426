"""GraspSupervisor: the grasp's state machine in abstract state, stepped by a periodic event.

The phases and every transition are the pure :func:`adagrasp_drake.control.grasp_sequence.advance`;
this system only reads its inputs into a :class:`~adagrasp_drake.control.grasp_sequence.
Measurements`, calls it from an unrestricted update event and writes the memory's commands to its
outputs. Only joint, tactile and controller signals enter, never the object's true pose.
"""

from __future__ import annotations

import math

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, LeafSystem, State

from adagrasp_drake.control.grasp_sequence import Measurements, Memory, Strategy, advance
from adagrasp_drake.control.messages import NO_ESTIMATE
from adagrasp_drake.control.sequence_options import SequenceOptions
from adagrasp_drake.robot import hand
from adagrasp_drake.robot.joints import ARM_JOINTS


class GraspSupervisor(LeafSystem):
    """The grasp's state machine (see the module docstring).

    Inputs: ``arm_state`` (the plant's arm state [q; v], twice the arm's joints), ``arm_goal_id``
    and ``arm_done`` (1 each, the arm controller's), ``state_function`` (one per finger) and
    ``p_BC_commanded`` (3 per finger) and ``tracking_error`` (one per finger) from the finger
    controller, ``in_contact`` (one per finger)
    from the tactile sensor, ``estimate`` (abstract ``PoseErrorEstimate``) and ``served_request``
    (1) from the estimator. Outputs: ``hand_command``, ``arm_goal`` and ``estimate_request``
    (abstract messages of :mod:`adagrasp_drake.control.messages`), ``phase`` (1, the
    :attr:`~adagrasp_drake.control.messages.Phase.index`), ``done`` (1), ``memory`` (abstract
    :class:`~adagrasp_drake.control.grasp_sequence.Memory`). ``period`` in s; raises ValueError
    unless it is finite and > 0.
    """

    def __init__(self, actions, initial: Memory, strategy: Strategy, options: SequenceOptions,
                 rule, *, period: float = 0.01):
        super().__init__()
        if not math.isfinite(period) or period <= 0:
            raise ValueError(f"supervisor period must be > 0 s, got {period!r}")
        self._actions = actions
        self._strategy = strategy
        self._options = options
        self._rule = rule
        self._n_arm = len(ARM_JOINTS)
        n = len(hand.FINGERS)
        self._arm_port = self.DeclareVectorInputPort("arm_state", 2 * self._n_arm)
        self._arm_goal_port = self.DeclareVectorInputPort("arm_goal_id", 1)
        self._arm_done_port = self.DeclareVectorInputPort("arm_done", 1)
        self._s_port = self.DeclareVectorInputPort("state_function", n)
        self._tips_port = self.DeclareVectorInputPort("p_BC_commanded", 3 * n)
        self._lag_port = self.DeclareVectorInputPort("tracking_error", n)
        self._contact_port = self.DeclareVectorInputPort("in_contact", n)
        self._estimate_port = self.DeclareAbstractInputPort(
            "estimate", AbstractValue.Make(NO_ESTIMATE))
        self._served_port = self.DeclareVectorInputPort("served_request", 1)
        self._memory = self.DeclareAbstractState(AbstractValue.Make(initial))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        ticket = {self.abstract_state_ticket(self._memory)}
        for port, field in (("hand_command", "hand_command"), ("arm_goal", "arm_goal"),
                            ("estimate_request", "request")):
            self.DeclareAbstractOutputPort(
                port, lambda field=field: AbstractValue.Make(getattr(initial, field)),
                lambda c, out, field=field: out.set_value(getattr(self.memory(c), field)),
                prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort(
            "phase", 1, lambda c, out: out.SetAtIndex(0, self.memory(c).phase.index),
            prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort(
            "done", 1, lambda c, out: out.SetAtIndex(0, 1.0 if self.memory(c).done else 0.0),
            prerequisites_of_calc=ticket)
        self.DeclareAbstractOutputPort(
            "memory", lambda: AbstractValue.Make(initial),
            lambda c, out: out.set_value(self.memory(c)), prerequisites_of_calc=ticket)

    def memory(self, context: Context) -> Memory:
        """The supervisor's memory in ``context`` (this system's)."""
        return context.get_abstract_state(self._memory).get_value()

    def measurements(self, context: Context) -> Measurements:
        """The inputs of ``context`` as :class:`Measurements`."""
        arm = self._arm_port.Eval(context)
        return Measurements(
            t=context.get_time(), arm_q=arm[:self._n_arm], arm_v=arm[self._n_arm:],
            arm_goal_id=int(round(self._arm_goal_port.Eval(context)[0])),
            arm_done=bool(self._arm_done_port.Eval(context)[0] > 0.5),
            state_function=self._s_port.Eval(context), p_BC_commanded=self._tips_port.Eval(context),
            in_contact=self._contact_port.Eval(context),
            tracking_error=self._lag_port.Eval(context),
            served_request=int(round(self._served_port.Eval(context)[0])),
            estimate=self._estimate_port.Eval(context))

    def _update(self, context: Context, state: State) -> None:
        memory = self.memory(context)
        if memory.done:
            return
        new = advance(memory, self.measurements(context), self._actions, self._strategy,
                      self._options, self._rule)
        if new is not memory:
            state.get_mutable_abstract_state(self._memory).set_value(new)
