"""The grasp's finite-state machine as a pure function, :func:`advance`: (memory, measurements,
options) -> memory, the new memory holding the commands to the hand, the arm and the estimator.

Phases (:class:`~adagrasp_drake.control.messages.Phase`), each with a timeout:

* ``approach``: the arm brings the open hand down to the planned pre-grasp pose. A fingertip that
  touches the object on the way (an object far off its nominal pose) stops the arm where it is
  (a guarded move); the pre-grasp then starts from there.
* ``pregrasp``: the fingers close from the open hand to the starts of their approach lines (at
  the lead speed) and on along them. Under the state-function strategies each
  finger stops on touch and holds a small force; the phase ends when every planned finger is in
  contact or missed and has stayed so for ``settle_s``. A finger has missed once it is the
  overtravel past its expected contact: 30 mm in the first pre-grasp and after a search, the
  refined 10 mm on lines aimed by an estimate (after a finger or arm compensation). Under
  ``impedance`` the fingers go to their planned contacts and the phase ends when every
  commanded point has arrived, or has stopped short (held back by the object) for
  ``settle_s``.
* ``estimate`` (adaptive only): the ContactPoseEstimator fits the pose error to the contacts
  (rotating bodies: Δx, Δy; others: first Δθ, then, after the arm has turned, Δx, Δy), and the
  compensation rule (:func:`adagrasp_drake.grasp.compensation.decide`) judges what is left of it
  after the compensations made so far: ``none`` grasps; ``fingers`` retracts and reaches again on
  replanned lines (``finger_compensation``); ``arm`` retracts, moves the palm with the estimated
  object (``arm_compensation``: up by the approach height, across, down, so that the open hand
  clears the object) and pre-grasps again, at most ``max_arm_compensations`` times
  (then the fingers compensate what is left). A planned finger that finds nothing is
  information, not a fault: when a finger compensation leaves a finger without contact, the
  error is beyond what the fingers reach, and the contacts of that pre-grasp give a new
  estimate by which the arm moves (while arm compensations remain).
  When the contacts cannot determine the pose (too few, all on one face), the arm *searches*:
  the estimator's search pose, the least motion that puts the contacts on the object's surface
  and keeps it clear of the paths where fingers met nothing
  (:mod:`~adagrasp_drake.sensing.search`), is where the hand goes (``arm_compensation``, at most
  ``max_search_step_mm`` per move) before it pre-grasps again, at most ``max_search_moves``
  times; then, or when the search pose is where the hand already is, it grasps as is. With no
  touch at all the misses alone give the search pose (while searches remain; else
  ``no_contact``). A rule
  answer ``none`` is overruled to ``fingers`` when planned fingers found nothing (and were not
  held back) and the others alone would not hold the object: the misses show an error the
  rule's map did not expect.
* ``retract``: the fingers go back to the open hand (clear of the object wherever it is).
* ``grasp``: every finger presses with its grasp force ``F_g,i`` for ``grasp_settle_s`` (the
  phase ends then if every finger grasps or has missed, else at its timeout). Under
  the adaptive strategy a planned finger that ended the last pre-grasp without contact (missed,
  or still approaching at the timeout: a dead sensor, a stuck finger, or an object out of its
  reach) is left out and retracts, if the other fingers' expected contacts still give force
  closure (``dQ < 0``) and a force distribution within the fingertip limit holds the object with
  them (their grasp forces are then that distribution's); otherwise the grasp fails, naming
  the fingers: with ``finger_fault`` if one of them was seen held back (its measured fingertip
  lagging the command by more than :data:`BLOCKED_LAG` without a touch: stuck, or pressing with
  a dead sensor), else with ``missed``. The baselines grasp with every planned finger.
* ``lift``: the palm rises ``lift_mm``; ``hold``: still for ``hold_s``; ``shake``: out
  ``shake_mm`` sideways and back. Losing tactile contact (fewer than two fingertips touching for
  0.1 s) in these phases ends in ``failed`` with ``dropped``.
* ``success`` or ``failed`` (with a reason): the supervisor is done.

Every transition can be tested with fixed inputs; the
:class:`~adagrasp_drake.systems.supervisor.GraspSupervisor` LeafSystem only reads its inputs into
a :class:`Measurements`, calls :func:`advance` from an update event and writes the outputs. Only
joint, tactile and controller signals enter, never the object's true pose.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from pydrake.math import RigidTransform

from adagrasp_drake.control.finger_control import CONTACT, GRASP, MISSED
from adagrasp_drake.control.messages import (
    NO_ESTIMATE, ArmGoal, EstimateRequest, HandCommand, Phase)
from adagrasp_drake.control.sequence_options import SequenceOptions
from adagrasp_drake.grasp.compensation import decide
from adagrasp_drake.objects.pose import PoseError
from adagrasp_drake.robot import hand
from adagrasp_drake.robot.arm_ik import ArmIKError
from adagrasp_drake.sensing.estimation import PoseErrorEstimate

TERMINAL = (Phase.SUCCESS, Phase.FAILED)
HOLDING = (Phase.LIFT, Phase.HOLD, Phase.SHAKE)
"""The phases in which the object must stay in the hand."""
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
MIN_SEARCH_SHIFT = 1e-3
"""A search move shorter than this (m), and turning less than :data:`MIN_SEARCH_TURN`, is not
made: the hand is already where the evidence says it should look."""
MIN_SEARCH_TURN = float(np.radians(1.0))
"""See :data:`MIN_SEARCH_SHIFT`, rad."""
BLOCKED_LAG = 0.003
"""A finger without a touch whose measured fingertip lags its command by more than this is held
back (stuck, or pressing with a dead sensor), m: a free finger tracks within 0.2 mm, and a sensed
touch (under 1 N) bends the position loop by about 1 mm."""


@dataclass(frozen=True)
class Measurements:
    """The supervisor's inputs at one update: time (s), the arm's measured joint angles and
    speeds (rad, rad/s), the id of the arm goal being served and whether its motion is done, the
    fingers' state functions, commanded tip points (base frames, m) and tracking errors (m; None:
    not measured), the fingertips' contact flags, and the estimator's answer."""

    t: float
    arm_q: np.ndarray
    arm_v: np.ndarray
    arm_goal_id: int
    arm_done: bool
    state_function: np.ndarray
    p_BC_commanded: np.ndarray
    in_contact: np.ndarray
    served_request: int = 0
    estimate: PoseErrorEstimate = NO_ESTIMATE
    tracking_error: np.ndarray | None = None


@dataclass(frozen=True)
class Memory:
    """The supervisor's abstract state.

    ``phase`` and when it began; ``log`` of finished phases (phase, start, end); the outputs
    ``hand_command``, ``arm_goal`` and ``request`` (to the estimator);
    the current approach ``lines`` (N_c frame) and the arm compensation ``compensated`` so far
    with the palm target ``X_WP``; the estimates made and the compensations chosen; settle and
    drop timers; whether a probe finger takes part (``probing``) and the approach was stopped by
    a touch (``stopped``); the lines and probe flag of the fingers a retraction waits for
    (``retracting``); the planned fingers the last pre-grasp ended without contact (``silent``),
    those whose joints showed them held back without a touch (``blocked``), those left out of the
    grasp (``released``) and the grasp forces of the others (``grasp_forces``, one per plan
    finger; empty: the planned ones); the poses the arm searched from (``searches``, each the
    compensation it moved to); whether the estimate awaited follows a finger compensation
    that left fingers without contact (``escalating``: the arm compensates next) or a
    pre-grasp in which no finger touched (``untouched``: only a search can follow); ``outcome``
    (the failure reason, or "" on success).
    """

    phase: Phase
    phase_start: float
    hand_command: HandCommand
    arm_goal: ArmGoal
    lines: tuple
    X_WP: object
    log: tuple = ()
    request: EstimateRequest = EstimateRequest()
    compensated: PoseError = PoseError()
    arm_moves: int = 0
    estimates: tuple = ()
    compensations: tuple = ()
    decisions: tuple = ()
    next_phase: Phase | None = None
    retracting: tuple = ()
    probing: bool = False
    stopped: bool = False
    last_states: tuple = ()
    stable_since: float = 0.0
    lost_since: float | None = None
    silent: tuple = ()
    blocked: tuple = ()
    escalating: bool = False
    released: tuple = ()
    grasp_forces: tuple = ()
    searches: tuple = ()
    untouched: bool = False
    outcome: str | None = None
    notes: tuple = field(default_factory=tuple)

    @property
    def done(self) -> bool:
        return self.phase in TERMINAL

    def __deepcopy__(self, memo) -> Memory:
        return self  # immutable: Drake's state copies need not duplicate it


@dataclass(frozen=True)
class Strategy:
    """What the strategy switches on: state-function coordination, and estimation with
    compensation."""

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
    return Memory(phase=Phase.APPROACH, phase_start=0.0, hand_command=HandCommand(),
                  arm_goal=ArmGoal(1, approach.waypoints, min_duration=approach.duration),
                  lines=actions.planned_lines,
                  X_WP=approach.X_WP)


def _enter(memory: Memory, phase: Phase, t: float, **changes) -> Memory:
    """Memory in ``phase`` from ``t``: the old phase logged, timers reset (the drop timer runs on
    through the holding phases), ``changes`` applied."""
    log = memory.log + ((memory.phase, memory.phase_start, t),)
    lost = memory.lost_since if memory.phase in HOLDING and phase in HOLDING else None
    return replace(memory, phase=phase, phase_start=t, log=log, last_states=(), stable_since=t,
                   lost_since=lost, **changes)


def _fail(memory: Memory, t: float, reason: str, note: str = "") -> Memory:
    notes = memory.notes + ((note,) if note else ())
    return _enter(memory, Phase.FAILED, t, outcome=reason, notes=notes)


def _arm(memory: Memory, motion, **changes) -> dict:
    """Changes that request ``motion`` from the arm controller."""
    goal_id = memory.arm_goal.goal_id + 1
    return dict(arm_goal=ArmGoal(goal_id, motion.waypoints, min_duration=motion.duration,
                                 **changes), X_WP=motion.X_WP)


def _hand(actions, memory: Memory, mode: str, *, grasp: bool = False) -> HandCommand:
    """The hand command for ``mode`` on the memory's lines; a probe finger
    (adaptive pre-grasps of non-rotating bodies) reaches and retracts with the others and
    retracts when they grasp."""
    probe = ({"reach": "reach", "retract": "retract", "grasp": "retract"}[mode]
             if memory.probing else "")
    return actions.command(mode, memory.lines, grasp=grasp, probe=probe,
                           released=memory.released, grasp_forces=memory.grasp_forces,
                           refined=_refined(memory))


def _refined(memory: Memory) -> bool:
    """Whether the lines are aimed by an estimate: the last compensation was the fingers' or
    the arm's (not a search, and not the first pre-grasp), so a miss comes after the refined
    overtravel."""
    return bool(memory.compensations) and memory.compensations[-1] in ("finger", "arm")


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
    return (m.arm_goal_id >= memory.arm_goal.goal_id and bool(m.arm_done)
            and float(np.max(np.abs(m.arm_v))) < ARM_AT_REST)


def _stable(memory: Memory, key: tuple, t: float) -> Memory:
    """Memory whose settle timer restarts whenever ``key`` changes."""
    if key != memory.last_states:
        return replace(memory, last_states=key, stable_since=t)
    return memory


def _timeout(options: SequenceOptions, phase: Phase) -> float:
    """How long ``phase`` may last, s."""
    return {Phase.APPROACH: options.approach_timeout_s,
            Phase.PREGRASP: options.pregrasp_timeout_s,
            Phase.FINGER_COMPENSATION: options.pregrasp_timeout_s,
            Phase.ESTIMATE: options.estimate_timeout_s, Phase.RETRACT: options.retract_timeout_s,
            Phase.ARM_COMPENSATION: options.arm_compensation_timeout_s,
            Phase.GRASP: options.grasp_timeout_s, Phase.LIFT: options.lift_timeout_s,
            Phase.HOLD: options.hold_s + 2 * DROP_TIME,
            Phase.SHAKE: options.shake_timeout_s}[phase]


def advance(memory: Memory, m: Measurements, actions, strategy: Strategy,
            options: SequenceOptions, rule) -> Memory:
    """One supervisor step: the new memory from the old and the measurements ``m``.

    ``actions`` is the :class:`~adagrasp_drake.control.grasp_actions.GraspActions` of the grasp,
    ``rule`` the object's compensation rule. Never raises for what the simulation does: an
    unreachable arm goal or a timeout ends in ``failed`` with a reason.
    """
    if memory.done:
        return memory
    t = m.t
    elapsed = t - memory.phase_start
    phase = memory.phase
    try:
        if phase is Phase.APPROACH:
            touched = [f for f, c in zip(hand.FINGERS, m.in_contact) if c > 0.5]
            if touched and not memory.stopped:
                notes = memory.notes + (f"{', '.join(touched)} touched the object during the "
                                        f"approach at t = {t:.2f} s: the arm stopped there",)
                return replace(memory, notes=notes, stopped=True,
                               **_arm(memory, actions.hold(m.arm_q)))
            if _arm_settled(memory, m):
                probing = strategy.adaptive and actions.probe is not None
                memory = replace(memory, probing=probing)
                return _enter(memory, Phase.PREGRASP, t,
                              hand_command=_hand(actions, memory, "reach"))
        elif phase in (Phase.PREGRASP, Phase.FINGER_COMPENSATION):
            return _pregrasp(memory, m, actions, strategy, options)
        elif phase is Phase.ESTIMATE:
            if m.served_request >= memory.request.request_id:
                return _decide(memory, m, actions, options, rule)
        elif phase is Phase.RETRACT:
            if _arrived(m, actions.open_tips(*memory.retracting)):
                if memory.next_phase is Phase.ARM_COMPENSATION:
                    motion = actions.move_over(m.arm_q, actions.palm_pose(memory.compensated),
                                               options.palm_speed_mm_s / 1000.0,
                                               options.approach_height_mm / 1000.0)
                    return _enter(memory, Phase.ARM_COMPENSATION, t, **_arm(memory, motion))
                return _enter(memory, Phase.FINGER_COMPENSATION, t,
                              hand_command=_hand(actions, memory, "reach"))
        elif phase is Phase.ARM_COMPENSATION:
            if _arm_settled(memory, m):
                return _enter(memory, Phase.PREGRASP, t,
                              hand_command=_hand(actions, memory, "reach"))
        elif phase is Phase.GRASP:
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
    if phase is Phase.ESTIMATE:
        return _start_grasp(memory, t, actions, notes=memory.notes + ("estimate timed out",))
    return _fail(memory, t, f"{phase.value}_timeout")


def _start_grasp(memory: Memory, t: float, actions, **changes) -> Memory:
    """Enter the grasp with ``changes``, leaving out the ``silent`` fingers if the others still
    hold the object, else fail: with ``finger_fault`` when a silent finger's joints showed it
    held back, else with ``missed`` (see the module docstring)."""
    memory = replace(memory, **changes)
    if memory.silent:
        names = ", ".join(memory.silent)
        faulty = [f for f in memory.silent if f in memory.blocked]
        reason = "finger_fault" if faulty else "missed"
        why = (f"{names} never reported contact" +
               (f" ({', '.join(faulty)} held back: stuck, or a dead sensor)" if faulty else ""))
        rest = actions.remaining(memory.lines, memory.silent)
        if not rest.dq < 0.0:
            return _fail(memory, t, reason,
                         f"{why}; the other fingers' expected contacts give no force closure "
                         f"(dQ = {rest.dq:.3f})")
        if rest.grasp_forces is None:
            return _fail(memory, t, reason,
                         f"{why}; no grasp forces within the fingertip limit hold the object "
                         f"with the other fingers (dQ = {rest.dq:.3f})")
        memory = replace(memory, released=memory.silent, grasp_forces=rest.grasp_forces,
                         notes=memory.notes + (f"grasping without {names}, which never reported "
                                               f"contact: the other fingers' expected contacts "
                                               f"give dQ = {rest.dq:.3f}",))
    return _enter(memory, Phase.GRASP, t, hand_command=_hand(actions, memory, "grasp", grasp=True))


def _pregrasp(memory: Memory, m: Measurements, actions, strategy: Strategy,
              options: SequenceOptions) -> Memory:
    t = m.t
    fingers = _planned(actions, memory)
    s = np.asarray(m.state_function, float)
    touching = int(sum(1 for i in fingers if s[i] == CONTACT))
    if strategy.coordinated:  # without the state function a pressing finger is no fault
        memory = _watch_lag(memory, m, fingers, s)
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
    notes = memory.notes + ((f"{memory.phase.value} timed out",) if timed_out else ())
    silent = tuple(f for f, line in zip(actions.fingers, memory.lines)
                   if line is not None and s[hand.FINGERS.index(f)] != CONTACT
                   ) if strategy.adaptive else ()
    missed = _unexplained(memory, [hand.FINGERS[i] for i in fingers if s[i] == MISSED])
    swept = (actions.swept_paths(memory.lines, memory.probing, missed, _refined(memory))
             if strategy.adaptive else ())
    if touching == 0 and strategy.coordinated:
        note = "pre-grasp ended with no finger touching" + (" (timeout)" if timed_out else "")
        if not (swept and len(memory.searches) < options.max_search_moves):
            return _fail(memory, t, "no_contact", note)
        return _enter(memory, Phase.ESTIMATE, t, request=_request(actions, memory, swept),
                      notes=notes + (note + ": looking where the misses leave room",),
                      silent=silent, untouched=True)
    if strategy.adaptive and memory.phase is Phase.PREGRASP:
        return _enter(memory, Phase.ESTIMATE, t, request=_request(actions, memory, swept),
                      notes=notes, silent=silent)
    unexplained = _unexplained(memory, silent)
    if unexplained and memory.arm_moves < options.max_arm_compensations:
        # The replanned lines found nothing for these fingers: the error is beyond what the
        # fingers reach, so estimate again from this pre-grasp's contacts and move the arm.
        notes += (f"{', '.join(unexplained)} found no contact after the finger compensation: "
                  "estimating again, for the arm",)
        return _enter(memory, Phase.ESTIMATE, t, request=_request(actions, memory, swept),
                      notes=notes, silent=silent, escalating=True)
    return _start_grasp(memory, t, actions, notes=notes, silent=silent)


def _unexplained(memory: Memory, fingers) -> list[str]:
    """The ``fingers`` (names) not seen held back: their silence is information, not a fault."""
    return [f for f in fingers if f not in memory.blocked]


def _request(actions, memory: Memory, swept=()) -> EstimateRequest:
    """The next estimate request, with the ``swept`` paths of the fingers that met nothing:
    rotating bodies everything; others Δθ first, then (after the arm has turned) Δx, Δy."""
    components = ("all" if actions.obj.rotating else
                  "angle" if memory.arm_moves == 0 else "position")
    return EstimateRequest(memory.request.request_id + 1, components, memory.compensated,
                           tuple(swept))


def _watch_lag(memory: Memory, m: Measurements, fingers, s: np.ndarray) -> Memory:
    """Memory with the fingers (of ``fingers``, not touching) whose tracking error exceeds
    :data:`BLOCKED_LAG` added to ``blocked``, noted once."""
    if m.tracking_error is None:
        return memory
    lag = np.asarray(m.tracking_error, float)
    held = [hand.FINGERS[i] for i in fingers if s[i] != CONTACT and lag[i] > BLOCKED_LAG
            and hand.FINGERS[i] not in memory.blocked]
    if not held:
        return memory
    text = ", ".join(f"{f} {1000 * lag[hand.FINGERS.index(f)]:.1f} mm" for f in held)
    return replace(memory, blocked=memory.blocked + tuple(held),
                   notes=memory.notes + (f"held back without a touch at t = {m.t:.2f} s (joints "
                                         f"lag the command: {text})",))


def _decide(memory: Memory, m: Measurements, actions, options: SequenceOptions, rule) -> Memory:
    """The estimate is in: compensate what the rule says, or grasp. A refused estimate sends
    the arm searching while searches remain; else, in an escalation, the arm moves by the last
    estimate made, and otherwise the hand grasps as is."""
    t = m.t
    estimate, reused = m.estimate, False
    if not estimate.valid:
        searching = _search(memory, m, actions, options)
        if searching is not None:
            return searching
        if memory.untouched:
            return _fail(memory, t, "no_contact", "pre-grasp ended with no finger touching, "
                         f"and the misses give no search move ({estimate.reason})")
        if not (memory.escalating and memory.estimates):
            return _start_grasp(memory, t, actions, decisions=memory.decisions + ("none",),
                                notes=memory.notes + (f"estimate refused: {estimate.reason}; "
                                                      "grasping as is",))
        estimate, reused = memory.estimates[-1], True
    total = estimate.as_pose_error()
    residual = total.relative_to(memory.compensated)
    decision = decide(rule, residual, rotating=actions.obj.rotating)
    estimates = memory.estimates if reused else memory.estimates + (estimate,)
    notes = memory.notes + ((f"estimate refused: {m.estimate.reason}; the last estimate stands",)
                            if reused else
                            (f"estimate {len(estimates)}: {decision.action} ({decision.reason})",))
    action = decision.action
    unexplained = _unexplained(memory, memory.silent)
    if action == "none" and unexplained and not actions.remaining(memory.lines,
                                                                  memory.silent).holds:
        # The misses contradict "grasp as is": the estimated error is larger than the rule
        # allows here, so the fingers go to where the estimate puts the object.
        action = "fingers"
        notes += (f"{', '.join(unexplained)} found no contact and the other fingers alone do "
                  "not hold the object: the fingers compensate",)
    if memory.escalating:
        action = "arm"
        notes += ("the fingers could not compensate: the arm moves by the estimate",)
    if action == "arm" and memory.arm_moves >= options.max_arm_compensations:
        action = "fingers"
        notes += ("arm compensations used up: the fingers compensate",)
    common = dict(estimates=estimates, notes=notes, decisions=memory.decisions + (action,),
                  retracting=(memory.lines, memory.probing), escalating=False)
    if action == "none":
        return _start_grasp(memory, t, actions, **common)
    if action == "arm":
        # Undetermined components are reported as 0 relative to the pose believed so far, so
        # the arm moves by what was seen.
        return _retract_for_arm(memory, t, actions, total, "arm", **common,
                                arm_moves=memory.arm_moves + 1)
    lines, _ = actions.compensated_lines(residual)
    if sum(line is not None for line in lines) < 2:
        return _fail(memory, t, "no_reachable_targets",
                     "finger compensation found reachable targets for fewer than two fingers")
    return _enter(memory, Phase.RETRACT, t, **common, next_phase=Phase.FINGER_COMPENSATION,
                  compensations=memory.compensations + ("finger",), probing=False, lines=lines,
                  hand_command=_hand(actions, memory, "retract"))


def _search(memory: Memory, m: Measurements, actions, options: SequenceOptions
            ) -> Memory | None:
    """The memory retracting for a search move towards the refused estimate's search pose
    (at most ``max_search_step_mm``), or None when it has none, the searches are used up or the
    move would be too small to tell anything new."""
    target = m.estimate.search
    if target is None or len(memory.searches) >= options.max_search_moves:
        return None
    step = target.relative_to(memory.compensated)
    scale = min(1.0, options.max_search_step_mm / 1000.0 / max(step.shift, 1e-12))
    step = PoseError(scale * step.dx, scale * step.dy, scale * step.dtheta)
    if step.shift < MIN_SEARCH_SHIFT and abs(step.dtheta) < MIN_SEARCH_TURN:
        return None
    goal = memory.compensated.then(step)
    note = (f"estimate refused: {m.estimate.reason}; search {len(memory.searches) + 1}: the arm "
            f"moves the hand by ({1000 * step.dx:.1f}, {1000 * step.dy:.1f}) mm, "
            f"{np.degrees(step.dtheta):.1f} deg towards the search pose")
    return _retract_for_arm(memory, m.t, actions, goal, "search", notes=memory.notes + (note,),
                            decisions=memory.decisions + ("search",),
                            retracting=(memory.lines, memory.probing), escalating=False,
                            untouched=False, searches=memory.searches + (goal,))


def _retract_for_arm(memory: Memory, t: float, actions, goal: PoseError, kind: str,
                     **changes) -> Memory:
    """Retract, then move the arm to the compensation ``goal`` (a ``kind`` of compensation:
    "arm" or "search"), with ``changes``. The hand goes back to the plan relative to the object
    believed: the planned lines (after an escalation they were replanned ones) and the
    probe."""
    return _enter(memory, Phase.RETRACT, t, **changes, next_phase=Phase.ARM_COMPENSATION,
                  lines=actions.planned_lines, probing=actions.probe is not None,
                  compensated=goal, compensations=memory.compensations + (kind,),
                  hand_command=_hand(actions, memory, "retract"))


def _grasp(memory: Memory, m: Measurements, actions, options: SequenceOptions) -> Memory:
    t = m.t
    fingers = _planned(actions, replace(memory, probing=False))
    s = np.asarray(m.state_function, float)
    grasping = sum(1 for i in fingers if s[i] == GRASP)
    # A finger that went its line and the overtravel without a touch will not grasp now: the
    # phase need not wait for the timeout on it.
    settled = all(s[i] in (GRASP, MISSED) for i in fingers)
    elapsed = t - memory.phase_start
    if elapsed >= options.grasp_settle_s and (settled or elapsed > options.grasp_timeout_s):
        if grasping < 2:
            return _fail(memory, t, "no_grasp", f"{grasping} finger(s) grasping")
        motion = actions.move(m.arm_q, _raised(memory.X_WP, options.lift_mm / 1000.0),
                              options.palm_speed_mm_s / 1000.0)
        return _enter(memory, Phase.LIFT, t, **_arm(memory, motion))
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
            return _fail(memory, t, "dropped",
                         f"{touching} fingertip(s) touching in {memory.phase.value}")
        memory = replace(memory, lost_since=lost)
    else:
        memory = replace(memory, lost_since=None)
    elapsed = t - memory.phase_start
    if memory.phase is Phase.LIFT and _arm_settled(memory, m):
        return _enter(memory, Phase.HOLD, t)
    if memory.phase is Phase.HOLD and elapsed >= options.hold_s:
        if options.shake_mm <= 0:
            if touching < 2:
                return memory
            return _enter(memory, Phase.SUCCESS, t, outcome="")
        motion = actions.shake(m.arm_q, memory.X_WP, options.shake_mm / 1000.0,
                               options.shake_speed_mm_s / 1000.0)
        return _enter(memory, Phase.SHAKE, t, **_arm(memory, motion, max_speed=SHAKE_SPEED))
    if (memory.phase is Phase.SHAKE and _arm_settled(memory, m) and elapsed >= 0.2
            and touching >= 2):
        return _enter(memory, Phase.SUCCESS, t, outcome="")
    if elapsed > _timeout(options, memory.phase):
        return _fail(memory, t, f"{memory.phase.value}_timeout")
    return memory
