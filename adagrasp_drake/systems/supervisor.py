"""GraspSupervisor: the grasp's finite-state machine, in abstract state, stepped by a periodic event.

Phases (:data:`PHASES`), each with a timeout:

* ``approach``: the arm brings the open hand down to the planned pre-grasp pose. A fingertip that
  touches the object on the way (an object far off its nominal pose) stops the arm where it is
  (a guarded move); the pre-grasp then starts from there.
* ``pregrasp``: the fingers close from the open hand to the starts of their approach lines (at
  the lead speed) and on along them. Under the state-function strategies each
  finger stops on touch and holds a small force; the phase ends when every planned finger is in
  contact or missed and has stayed so for ``settle_s``. Under ``impedance`` the fingers go to
  their planned contacts and the phase ends when every commanded point has arrived, or has
  stopped short (held back by the object) for ``settle_s``.
* ``estimate`` (adaptive only): the ContactPoseEstimator fits the pose error to the contacts
  (rotating bodies: Δx, Δy; others: first Δθ, then, after the arm has turned, Δx, Δy), and the
  compensation rule (:func:`adagrasp_drake.grasp.compensation.decide`) judges what is left of it after
  the compensations made so far: ``none`` grasps; ``fingers`` retracts and reaches again on
  replanned lines (``finger_compensation``); ``arm`` retracts, moves the palm with the estimated
  object (``arm_compensation``) and pre-grasps again, at most ``max_arm_compensations`` times
  (then the fingers compensate what is left).
* ``retract``: the fingers go back to the open hand (clear of the object wherever it is).
* ``grasp``: every finger presses with its grasp force ``F_g,i`` for ``grasp_settle_s``. Under
  the adaptive strategy a planned finger that ended the last pre-grasp without contact (missed,
  or still approaching at the timeout: a dead sensor, a stuck finger, or an object out of its
  reach) is left out and retracts, if the other fingers' expected contacts still give force
  closure (``dQ < 0``) and a force distribution within the fingertip limit holds the object with
  them (their grasp forces are then that distribution's); otherwise the grasp fails with
  ``finger_fault``, naming the fingers. The baselines grasp with every planned finger.
* ``lift``: the palm rises ``lift_mm``; ``hold``: still for ``hold_s``; ``shake``: out
  ``shake_mm`` sideways and back. Losing tactile contact (fewer than two fingertips touching for
  0.1 s) in these phases ends in ``failed`` with ``dropped``.
* ``success`` or ``failed`` (with a reason): the supervisor is done.

The logic is the pure function :func:`advance` (memory, measurements -> memory), so every
transition can be tested with fixed inputs; the LeafSystem only reads its inputs into a
:class:`Measurements`, calls it and writes the outputs. Only joint, tactile and controller signals
enter, never the object's true pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, Context, LeafSystem, State

from adagrasp_drake.robot import hand
from adagrasp_drake.robot.arm_ik import ArmIKError
from adagrasp_drake.grasp.compensation import decide
from adagrasp_drake.sensing.estimation import PoseErrorEstimate
from adagrasp_drake.control.finger_control import CONTACT, GRASP, MISSED
from adagrasp_drake.objects.pose import PoseError
from adagrasp_drake.sim.scenario import SequenceOptions
from adagrasp_drake.systems.arm_controller import ArmGoal
from adagrasp_drake.systems.finger_controller import HandCommand
from adagrasp_drake.systems.pose_estimator import COMPONENTS

PHASES = ("approach", "pregrasp", "estimate", "retract", "arm_compensation",
          "finger_compensation", "grasp", "lift", "hold", "shake", "success", "failed")
TERMINAL = ("success", "failed")
ARRIVED = 5e-4
"""A commanded fingertip within this of its target has arrived, m."""
ARM_AT_REST = 0.02
"""Largest arm joint speed at which a finished motion counts as settled, rad/s."""
STILL_RESOLUTION = 1e-4
"""Commanded fingertips that stay within this grid (m) for ``settle_s`` have stopped moving."""
DROP_TIME = 0.1
"""Tactile contact lost this long in lift, hold or shake means the object dropped, s."""
SHAKE_SPEED = 1.5
"""Peak joint speed allowed in the shake, rad/s."""


@dataclass(frozen=True)
class Measurements:
    """The supervisor's inputs at one update: time (s), the arm's measured joint angles and
    speeds (rad, rad/s), the id of the arm goal being served and whether its motion is done, the
    fingers' state functions and commanded
    tip points (base frames, m), the fingertips' contact flags, and the estimator's answer."""

    t: float
    arm_q: np.ndarray
    arm_v: np.ndarray
    arm_goal_id: int
    arm_done: bool
    state_function: np.ndarray
    p_BC_commanded: np.ndarray
    in_contact: np.ndarray
    served_request: int = 0
    estimate: PoseErrorEstimate | None = None


@dataclass(frozen=True)
class Memory:
    """The supervisor's abstract state.

    ``phase`` and when it began; ``log`` of finished phases (name, start, end); the outputs
    ``hand_command``, ``arm_goal``, ``request`` (estimator: id, component code, compensation);
    the current approach ``lines`` (N_c frame) and the arm compensation ``compensated`` so far
    with the palm target ``X_WP``; the estimates made and the compensations chosen; settle and
    drop timers; whether a probe finger takes part (``probing``) and the approach was stopped by
    a touch (``stopped``); the lines and probe flag of the fingers a retraction waits for
    (``retracting``); the planned fingers the last pre-grasp ended without contact (``silent``),
    those left out of the grasp (``released``) and the grasp forces of the others
    (``grasp_forces``, one per plan finger; empty: the planned ones); ``outcome`` (the failure
    reason, or "" on success).
    """

    phase: str
    phase_start: float
    hand_command: HandCommand
    arm_goal: ArmGoal | None
    lines: tuple
    X_WP: object
    log: tuple = ()
    request: tuple = (0, 0, 0.0, 0.0, 0.0)
    compensated: PoseError = PoseError()
    arm_moves: int = 0
    estimates: tuple = ()
    compensations: tuple = ()
    decisions: tuple = ()
    next_phase: str = ""
    retracting: tuple = ()
    probing: bool = False
    stopped: bool = False
    last_states: tuple = ()
    stable_since: float = 0.0
    lost_since: float | None = None
    silent: tuple = ()
    released: tuple = ()
    grasp_forces: tuple = ()
    outcome: str | None = None
    notes: tuple = field(default_factory=tuple)

    @property
    def done(self) -> bool:
        return self.phase in TERMINAL

    def __deepcopy__(self, memo) -> Memory:
        return self  # immutable: Drake's state copies need not duplicate it


@dataclass(frozen=True)
class Strategy:
    """What the strategy switches on: state-function coordination and estimation (+ compensation)."""

    coordinated: bool
    adaptive: bool

    @classmethod
    def named(cls, name: str) -> Strategy:
        table = {"impedance": cls(False, False), "force_coordination": cls(True, False),
                 "adaptive": cls(True, True)}
        if name not in table:
            raise ValueError(f"strategy must be one of {', '.join(table)}, got {name!r}")
        return table[name]


def initial_memory(actions, approach) -> Memory:
    """The memory at t = 0: the approach motion requested, the fingers holding the open hand."""
    return Memory(phase="approach", phase_start=0.0, hand_command=HandCommand(),
                  arm_goal=ArmGoal(1, approach.waypoints, min_duration=approach.duration),
                  lines=actions.planned_lines,
                  X_WP=approach.X_WP)


HOLDING = ("lift", "hold", "shake")
"""The phases in which the object must stay in the hand."""


def _enter(memory: Memory, phase: str, t: float, **changes) -> Memory:
    """Memory in ``phase`` from ``t``: the old phase logged, timers reset (the drop timer runs on
    through the holding phases), ``changes`` applied."""
    log = memory.log + ((memory.phase, memory.phase_start, t),)
    lost = memory.lost_since if memory.phase in HOLDING and phase in HOLDING else None
    return replace(memory, phase=phase, phase_start=t, log=log, last_states=(), stable_since=t,
                   lost_since=lost, **changes)


def _fail(memory: Memory, t: float, reason: str, note: str = "") -> Memory:
    notes = memory.notes + ((note,) if note else ())
    return _enter(memory, "failed", t, outcome=reason, notes=notes)


def _arm(memory: Memory, motion, **changes) -> dict:
    """Changes that request ``motion`` from the arm controller."""
    goal_id = (memory.arm_goal.goal_id if memory.arm_goal else 0) + 1
    return dict(arm_goal=ArmGoal(goal_id, motion.waypoints, min_duration=motion.duration,
                                 **changes), X_WP=motion.X_WP)


def _hand(actions, memory: Memory, mode: str, *, grasp: bool = False) -> HandCommand:
    """The hand command for ``mode`` on the memory's lines; a probe finger
    (adaptive pre-grasps of non-rotating bodies) reaches and retracts with the others and
    retracts when they grasp."""
    probe = ({"reach": "reach", "retract": "retract", "grasp": "retract"}[mode]
             if memory.probing else "")
    return actions.command(mode, memory.lines, grasp=grasp, probe=probe,
                           released=memory.released, grasp_forces=memory.grasp_forces)


def _planned(actions, memory: Memory) -> list[int]:
    """Indices (into ``hand.FINGERS``) of the fingers with a line and not released, the probe
    finger included."""
    names = [f for f, line in zip(actions.fingers, memory.lines)
             if line is not None and f not in memory.released]
    if memory.probing and actions.probe is not None:
        names.append(actions.probe[0])
    return [hand.FINGERS.index(f) for f in names]


def _arrived(m: Measurements, targets: dict) -> bool:
    tips = np.asarray(m.p_BC_commanded, float).reshape(-1, 3)
    return all(np.linalg.norm(tips[hand.FINGERS.index(f)] - p) < ARRIVED
               for f, p in targets.items())


def _arm_settled(memory: Memory, m: Measurements) -> bool:
    """The arm has finished the motion last requested and come to rest."""
    requested = memory.arm_goal.goal_id if memory.arm_goal is not None else 0
    return (m.arm_goal_id >= requested and bool(m.arm_done)
            and float(np.max(np.abs(m.arm_v))) < ARM_AT_REST)


def _stable(memory: Memory, key: tuple, t: float) -> Memory:
    """Memory whose settle timer restarts whenever ``key`` changes."""
    if key != memory.last_states:
        return replace(memory, last_states=key, stable_since=t)
    return memory


def _timeout(options: SequenceOptions, phase: str) -> float:
    return {"approach": options.approach_timeout_s, "pregrasp": options.pregrasp_timeout_s,
            "finger_compensation": options.pregrasp_timeout_s,
            "estimate": options.estimate_timeout_s, "retract": options.retract_timeout_s,
            "arm_compensation": options.arm_compensation_timeout_s,
            "grasp": options.grasp_timeout_s, "lift": options.lift_timeout_s,
            "hold": options.hold_s + 2 * DROP_TIME,
            "shake": options.shake_timeout_s}[phase]


def advance(memory: Memory, m: Measurements, actions, strategy: Strategy,
            options: SequenceOptions, rule) -> Memory:
    """One supervisor step: the new memory from the old and the measurements ``m``.

    ``actions`` is the :class:`~adagrasp_drake.control.grasp_actions.GraspActions` of the grasp, ``rule``
    the object's compensation rule. Never raises for what the simulation does: an unreachable
    arm goal or a timeout ends in ``failed`` with a reason.
    """
    if memory.done:
        return memory
    t = m.t
    elapsed = t - memory.phase_start
    phase = memory.phase
    try:
        if phase == "approach":
            touched = [f for f, c in zip(hand.FINGERS, m.in_contact) if c > 0.5]
            if touched and not memory.stopped:
                notes = memory.notes + (f"{', '.join(touched)} touched the object during the "
                                        f"approach at t = {t:.2f} s: the arm stopped there",)
                return replace(memory, notes=notes, stopped=True,
                               **_arm(memory, actions.hold(m.arm_q)))
            if _arm_settled(memory, m):
                probing = strategy.adaptive and actions.probe is not None
                memory = replace(memory, probing=probing)
                return _enter(memory, "pregrasp", t, hand_command=_hand(actions, memory, "reach"))
        elif phase in ("pregrasp", "finger_compensation"):
            return _pregrasp(memory, m, actions, strategy, options)
        elif phase == "estimate":
            if m.served_request >= memory.request[0]:
                return _decide(memory, m, actions, options, rule)
        elif phase == "retract":
            if _arrived(m, actions.open_tips(*memory.retracting)):
                if memory.next_phase == "arm_compensation":
                    motion = actions.move(m.arm_q, actions.palm_pose(memory.compensated),
                                          options.palm_speed_mm_s / 1000.0)
                    return _enter(memory, "arm_compensation", t, **_arm(memory, motion))
                return _enter(memory, "finger_compensation", t,
                              hand_command=_hand(actions, memory, "reach"))
        elif phase == "arm_compensation":
            if _arm_settled(memory, m):
                return _enter(memory, "pregrasp", t, hand_command=_hand(actions, memory, "reach"))
        elif phase == "grasp":
            return _grasp(memory, m, actions, options)
        elif phase in HOLDING:
            return _holding(memory, m, actions, options)
    except ArmIKError as error:
        return _fail(memory, t, "unreachable", str(error))
    if elapsed > _timeout(options, phase):
        return _on_timeout(memory, m, actions)
    return memory


def _on_timeout(memory: Memory, m: Measurements, actions) -> Memory:
    """A phase over its time: fail, except an estimate that never came (grasp as is)."""
    t, phase = m.t, memory.phase
    if phase == "estimate":
        return _start_grasp(memory, t, actions, notes=memory.notes + ("estimate timed out",))
    return _fail(memory, t, f"{phase}_timeout")


def _start_grasp(memory: Memory, t: float, actions, **changes) -> Memory:
    """Enter the grasp with ``changes``, leaving out the ``silent`` fingers if the others still
    hold the object, else fail with ``finger_fault`` (see the module docstring)."""
    memory = replace(memory, **changes)
    if memory.silent:
        names = ", ".join(memory.silent)
        rest = actions.remaining(memory.lines, memory.silent)
        if not rest.dq < 0.0:
            return _fail(memory, t, "finger_fault",
                         f"{names} never reported contact; the other fingers' expected contacts "
                         f"give no force closure (dQ = {rest.dq:.3f})")
        if rest.grasp_forces is None:
            return _fail(memory, t, "finger_fault",
                         f"{names} never reported contact; no grasp forces within the fingertip "
                         f"limit hold the object with the other fingers (dQ = {rest.dq:.3f})")
        memory = replace(memory, released=memory.silent, grasp_forces=rest.grasp_forces,
                         notes=memory.notes + (f"grasping without {names}, which never reported "
                                               f"contact: the other fingers' expected contacts "
                                               f"give dQ = {rest.dq:.3f}",))
    return _enter(memory, "grasp", t, hand_command=_hand(actions, memory, "grasp", grasp=True))


def _pregrasp(memory: Memory, m: Measurements, actions, strategy: Strategy,
              options: SequenceOptions) -> Memory:
    t = m.t
    fingers = _planned(actions, memory)
    s = np.asarray(m.state_function, float)
    touching = int(sum(1 for i in fingers if s[i] == CONTACT))
    if strategy.coordinated:
        memory = _stable(memory, tuple(int(s[i]) for i in fingers), t)
        complete = all(s[i] in (CONTACT, MISSED) for i in fingers)
    else:
        # Impedance: done when every commanded point has arrived at its planned contact, or has
        # stopped short of it (held back by the object) for settle_s.
        arrived = _arrived(m, actions.line_end_tips(memory.lines, memory.probing))
        tips = np.asarray(m.p_BC_commanded, float).reshape(-1, 3)[fingers]
        still = tuple(np.round(tips / STILL_RESOLUTION).astype(int).ravel())
        memory = _stable(memory, (arrived,) if arrived else still, t)
        complete = True
        touching = int(sum(np.asarray(m.in_contact)[fingers] > 0.5))
    timed_out = t - memory.phase_start > _timeout(options, memory.phase)
    if not ((complete and t - memory.stable_since >= options.settle_s) or timed_out):
        return memory
    if touching == 0 and strategy.coordinated:
        return _fail(memory, t, "no_contact",
                     "pre-grasp ended with no finger touching" + (" (timeout)" if timed_out
                                                                  else ""))
    notes = memory.notes + ((f"{memory.phase} timed out",) if timed_out else ())
    silent = tuple(f for f, line in zip(actions.fingers, memory.lines)
                   if line is not None and s[hand.FINGERS.index(f)] != CONTACT
                   ) if strategy.adaptive else ()
    if strategy.adaptive and memory.phase == "pregrasp":
        code = (COMPONENTS.index("all") if actions.obj.rotating else
                COMPONENTS.index("angle" if memory.arm_moves == 0 else "position"))
        c = memory.compensated
        request = (memory.request[0] + 1, code, c.dx, c.dy, c.dtheta)
        return _enter(memory, "estimate", t, request=request, notes=notes, silent=silent)
    return _start_grasp(memory, t, actions, notes=notes, silent=silent)


def _decide(memory: Memory, m: Measurements, actions, options: SequenceOptions, rule) -> Memory:
    """The estimate is in: compensate what the rule says, or grasp."""
    t = m.t
    estimate = m.estimate
    if estimate is None or not estimate.valid:
        why = estimate.reason if estimate is not None else "no estimate"
        return _start_grasp(memory, t, actions, decisions=memory.decisions + ("none",),
                            notes=memory.notes + (f"estimate refused: {why}; grasping as is",))
    total = estimate.as_pose_error()
    residual = total.relative_to(memory.compensated)
    decision = decide(rule, residual, rotating=actions.obj.rotating)
    estimates = memory.estimates + (estimate,)
    notes = memory.notes + (f"estimate {len(estimates)}: {decision.action} ({decision.reason})",)
    action = decision.action
    if action == "arm" and memory.arm_moves >= options.max_arm_compensations:
        action = "fingers"
        notes += ("arm compensations used up: the fingers compensate",)
    common = dict(estimates=estimates, notes=notes, decisions=memory.decisions + (action,),
                  retracting=(memory.lines, memory.probing))
    if action == "none":
        return _start_grasp(memory, t, actions, **common)
    if action == "arm":
        # Undetermined components are reported as 0 relative to the pose believed so far, so
        # the arm moves by what was seen.
        return _enter(memory, "retract", t, **common, next_phase="arm_compensation",
                      compensated=total, arm_moves=memory.arm_moves + 1,
                      compensations=memory.compensations + ("arm",),
                      hand_command=_hand(actions, memory, "retract"))
    lines, _ = actions.compensated_lines(residual)
    if sum(line is not None for line in lines) < 2:
        return _fail(memory, t, "no_reachable_targets",
                     "finger compensation found reachable targets for fewer than two fingers")
    return _enter(memory, "retract", t, **common, next_phase="finger_compensation",
                  compensations=memory.compensations + ("finger",), probing=False, lines=lines,
                  hand_command=_hand(actions, memory, "retract"))


def _grasp(memory: Memory, m: Measurements, actions, options: SequenceOptions) -> Memory:
    t = m.t
    fingers = _planned(actions, replace(memory, probing=False))
    s = np.asarray(m.state_function, float)
    grasping = sum(1 for i in fingers if s[i] == GRASP)
    elapsed = t - memory.phase_start
    if elapsed >= options.grasp_settle_s and (grasping == len(fingers)
                                              or elapsed > options.grasp_timeout_s):
        if grasping < 2:
            return _fail(memory, t, "no_grasp", f"{grasping} finger(s) grasping")
        motion = actions.move(m.arm_q, _raised(memory.X_WP, options.lift_mm / 1000.0),
                              options.palm_speed_mm_s / 1000.0)
        return _enter(memory, "lift", t, **_arm(memory, motion))
    return memory


def _raised(X_WP: RigidTransform, height: float) -> RigidTransform:
    return RigidTransform(X_WP.rotation(), X_WP.translation() + [0.0, 0.0, height])


def _holding(memory: Memory, m: Measurements, actions, options: SequenceOptions) -> Memory:
    """Lift, hold and shake, watching the fingertips for a drop."""
    t = m.t
    touching = int(np.sum(np.asarray(m.in_contact) > 0.5))
    if touching < 2:
        lost = memory.lost_since if memory.lost_since is not None else t
        if t - lost >= DROP_TIME:
            return _fail(memory, t, "dropped", f"{touching} fingertip(s) touching in {memory.phase}")
        memory = replace(memory, lost_since=lost)
    else:
        memory = replace(memory, lost_since=None)
    elapsed = t - memory.phase_start
    if memory.phase == "lift" and _arm_settled(memory, m):
        return _enter(memory, "hold", t)
    if memory.phase == "hold" and elapsed >= options.hold_s:
        if options.shake_mm <= 0:
            if touching < 2:
                return memory
            return _enter(memory, "success", t, outcome="")
        motion = actions.shake(m.arm_q, memory.X_WP, options.shake_mm / 1000.0,
                               options.shake_speed_mm_s / 1000.0)
        return _enter(memory, "shake", t, **_arm(memory, motion, max_speed=SHAKE_SPEED))
    if memory.phase == "shake" and _arm_settled(memory, m) and elapsed >= 0.2 and touching >= 2:
        return _enter(memory, "success", t, outcome="")
    if elapsed > _timeout(options, memory.phase):
        return _fail(memory, t, f"{memory.phase}_timeout")
    return memory


class GraspSupervisor(LeafSystem):
    """The grasp's state machine (see the module docstring).

    Inputs: ``arm_state`` (14, the plant's arm state), ``arm_goal_id`` and ``arm_done`` (1 each,
    the arm controller's), ``state_function`` (5)
    and ``p_BC_commanded`` (15) from the finger controller, ``in_contact`` (5) from the tactile
    sensor, ``estimate`` (abstract) and ``served_request`` (1) from the estimator. Outputs:
    ``hand_command`` and ``arm_goal`` (abstract), ``estimate_request`` (5), ``phase`` (1, index
    into PHASES), ``done`` (1), ``memory`` (abstract :class:`Memory`). ``period`` in s.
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
        n = len(hand.FINGERS)
        self._arm_port = self.DeclareVectorInputPort("arm_state", 14)
        self._arm_goal_port = self.DeclareVectorInputPort("arm_goal_id", 1)
        self._arm_done_port = self.DeclareVectorInputPort("arm_done", 1)
        self._s_port = self.DeclareVectorInputPort("state_function", n)
        self._tips_port = self.DeclareVectorInputPort("p_BC_commanded", 3 * n)
        self._contact_port = self.DeclareVectorInputPort("in_contact", n)
        self._estimate_port = self.DeclareAbstractInputPort("estimate", AbstractValue.Make(None))
        self._served_port = self.DeclareVectorInputPort("served_request", 1)
        self._memory = self.DeclareAbstractState(AbstractValue.Make(initial))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        ticket = {self.abstract_state_ticket(self._memory)}
        self.DeclareAbstractOutputPort(
            "hand_command", lambda: AbstractValue.Make(HandCommand()),
            lambda c, out: out.set_value(self.memory(c).hand_command), prerequisites_of_calc=ticket)
        self.DeclareAbstractOutputPort(
            "arm_goal", lambda: AbstractValue.Make(None),
            lambda c, out: out.set_value(self.memory(c).arm_goal), prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort(
            "estimate_request", 5,
            lambda c, out: out.SetFromVector(np.asarray(self.memory(c).request, float)),
            prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort(
            "phase", 1, lambda c, out: out.SetAtIndex(0, PHASES.index(self.memory(c).phase)),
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
            t=context.get_time(), arm_q=arm[:7], arm_v=arm[7:],
            arm_goal_id=int(round(self._arm_goal_port.Eval(context)[0])),
            arm_done=bool(self._arm_done_port.Eval(context)[0] > 0.5),
            state_function=self._s_port.Eval(context), p_BC_commanded=self._tips_port.Eval(context),
            in_contact=self._contact_port.Eval(context),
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
