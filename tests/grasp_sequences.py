"""A fake of the grasp actions and a stepper of the pure grasp sequence, for the sequence's tests
and the supervisor's.

The grasp actions are a fake (no plant, no IK): lines are sentinels with a start and an end
fingertip point, each finger has a fixed open-hand fingertip point (where ``retract`` goes, away
from every line), commands record their mode, arm motions are fixed waypoints. Times are chosen
well clear of every threshold so that floating-point rounding never decides a test.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
from pydrake.math import RigidTransform

from adagrasp_drake.robot import hand
from adagrasp_drake.robot.arm_ik import ArmIKError
from adagrasp_drake.grasp.compensation import decide, rule_for
from adagrasp_drake.sensing.estimation import PoseErrorEstimate
from adagrasp_drake.sensing.search import SweptPath
from adagrasp_drake.control.finger_control import CONTACT, FREE, GRASP
from adagrasp_drake.control.grasp_actions import RemainingGrasp
from adagrasp_drake.objects.pose import PoseError
from adagrasp_drake.control.grasp_sequence import (
    Measurements, Strategy, advance, initial_memory)
from adagrasp_drake.control.messages import NO_ESTIMATE, HandCommand, Phase
from adagrasp_drake.control.sequence_options import SequenceOptions

SPHERE = rule_for("sphere_d72")  # rotating
BLOCK = rule_for("block_31x62x100")  # not rotating
OPTIONS = SequenceOptions()


# ----------------------------------------------------------------------------- the fake actions

@dataclass(frozen=True)
class Line:
    """A sentinel approach line: its start and end fingertip points (finger base frame, m)."""

    name: str
    start: tuple
    end: tuple


PLANNED = (Line("thumb0", (0.01, 0.00, 0.05), (0.03, 0.00, 0.05)),
           Line("index0", (0.02, 0.01, 0.06), (0.04, 0.01, 0.06)),
           Line("middle0", (0.02, -0.01, 0.06), (0.04, -0.01, 0.06)))
REPLANNED = (Line("thumb1", (0.015, 0.002, 0.05), (0.035, 0.002, 0.05)),
             Line("index1", (0.025, 0.012, 0.06), (0.045, 0.012, 0.06)),
             Line("middle1", (0.025, -0.008, 0.06), (0.045, -0.008, 0.06)))


PROBE = ("ring", Line("probe", (0.03, 0.02, 0.04), (0.03, 0.03, 0.04)))

OPEN = {"thumb": (-0.01, 0.00, 0.09), "index": (0.00, 0.01, 0.10), "middle": (0.00, -0.01, 0.10),
        "ring": (0.00, -0.03, 0.09), "little": (0.00, -0.05, 0.08)}
"""Each finger's fingertip in the open hand (base frame, m): like the real one, it depends on the
finger only, not on its line, and is far from every line's start and end."""


class Command(HandCommand):
    """A HandCommand that remembers how it was asked for."""

    def __init__(self, mode, lines, grasp, probe, released=(), grasp_forces=None,
                 refined=False):
        super().__init__()
        self.mode, self.lines, self.grasp, self.probe = mode, tuple(lines), grasp, probe
        self.released, self.grasp_forces, self.refined = tuple(released), grasp_forces, refined


@dataclass
class Motion:
    waypoints: np.ndarray
    X_WP: RigidTransform
    duration: float


class FakeActions:
    """What the supervisor calls on GraspActions, recording the calls."""

    fingers = ("thumb", "index", "middle")

    def __init__(self, *, rotating=True, planned=PLANNED, replanned=REPLANNED, ik_fails=False,
                 probe=None, remaining_dq=-0.1, remaining_holds=True):
        self.obj = SimpleNamespace(rotating=rotating)
        self.probe = probe
        self.remaining_dq = remaining_dq
        self.remaining_holds = remaining_holds
        self.remainders = []
        self.planned_lines = tuple(planned)
        self.replanned = tuple(replanned)
        self.ik_fails = ik_fails
        self.moves = []
        self.clearances = []
        self.shakes = []
        self.residuals = []
        self.palm_errors = []
        self.holds = []

    def command(self, mode, lines, *, grasp=False, probe="", released=(), grasp_forces=None,
                refined=False):
        return Command(mode, lines, grasp, probe, released, grasp_forces, refined)

    def remaining(self, lines, dropped):
        """``remaining_dq`` (inf for fewer than two fingers left) and, if ``remaining_holds``,
        grasp forces of 2 N for each finger left."""
        self.remainders.append((tuple(lines), tuple(dropped)))
        kept = [f for f, line in zip(self.fingers, lines) if line is not None and f not in dropped]
        forces = tuple(2.0 if f in kept else 0.0 for f in self.fingers)
        return RemainingGrasp(self.remaining_dq if len(kept) >= 2 else math.inf,
                              forces if self.remaining_holds else None)

    def _entries(self, lines, probe):
        entries = list(zip(self.fingers, lines))
        if probe and self.probe is not None:
            entries.append(self.probe)
        return [(f, l) for f, l in entries if l is not None]

    def line_start_tips(self, lines, probe=False):
        return {f: np.array(l.start) for f, l in self._entries(lines, probe)}

    def line_end_tips(self, lines, probe=False):
        return {f: np.array(l.end) for f, l in self._entries(lines, probe)}

    def open_tips(self, lines, probe=False):
        return {f: np.array(OPEN[f]) for f, _ in self._entries(lines, probe)}

    def swept_paths(self, lines, probe, fingers, refined=False):
        """A path from each of ``fingers``' line start to its end (radius 8 mm; 4 mm on
        ``refined`` lines, to tell them apart)."""
        return tuple(SweptPath(l.start, l.end, 0.004 if refined else 0.008, f)
                     for f, l in self._entries(lines, probe) if f in fingers)

    def compensated_lines(self, residual):
        self.residuals.append(residual)
        moved = tuple(f for f, l in zip(self.fingers, self.replanned) if l is not None)
        return self.replanned, moved

    def palm_pose(self, pose_error):
        self.palm_errors.append(pose_error)
        return RigidTransform([0.5 + pose_error.dx, pose_error.dy, 0.3])

    def move(self, q_arm, X_WP, speed):
        if self.ik_fails:
            raise ArmIKError("no arm configuration reaches the palm pose")
        self.moves.append((np.array(q_arm), X_WP, speed))
        return Motion(np.tile(np.asarray(q_arm) + 0.1, (3, 1)), X_WP, 2.0)

    def move_over(self, q_arm, X_WP, speed, clearance):
        self.clearances.append(clearance)
        return self.move(q_arm, X_WP, speed)

    def hold(self, q_arm):
        self.holds.append(np.array(q_arm))
        return Motion(np.asarray(q_arm, float).reshape(1, -1), X_STOPPED, 0.0)

    def shake(self, q_arm, X_WP, amplitude, speed):
        self.shakes.append((np.array(q_arm), X_WP, amplitude, speed))
        return Motion(np.tile(np.asarray(q_arm) - 0.1, (5, 1)), X_WP, 1.5)


Q_START = np.linspace(-0.3, 0.3, 7)
X_PREGRASP = RigidTransform([0.5, 0.0, 0.3])
X_STOPPED = RigidTransform([0.5, 0.0, 0.32])
APPROACH = Motion(np.vstack([Q_START, Q_START + 0.2]), X_PREGRASP, 3.0)


# ----------------------------------------------------------------------------- inputs

def states(**by_finger) -> np.ndarray:
    """State functions, FREE unless given by finger name."""
    s = np.full(len(hand.FINGERS), float(FREE))
    for f, v in by_finger.items():
        s[hand.FINGERS.index(f)] = v
    return s


def contacts(*fingers) -> np.ndarray:
    return np.array([1.0 if f in fingers else 0.0 for f in hand.FINGERS])


def tips(targets: dict, offset=(0.0, 0.0, 0.0)) -> np.ndarray:
    """p_BC_commanded with the given fingers at their targets (+ offset), the others at 0."""
    p = np.zeros((len(hand.FINGERS), 3))
    for f, target in targets.items():
        p[hand.FINGERS.index(f)] = np.asarray(target) + offset
    return p.ravel()


def estimate(dx=0.0, dy=0.0, dtheta=0.0, *, valid=True, reason="") -> PoseErrorEstimate:
    return PoseErrorEstimate(dx, dy, dtheta, 1e-4, (0, 1, 2), (), valid, reason)


ALL_CONTACT = states(thumb=CONTACT, index=CONTACT, middle=CONTACT)
ALL_GRASP = states(thumb=GRASP, index=GRASP, middle=GRASP)
HOLDING = contacts("thumb", "index", "middle")


class Run:
    """One supervisor run with the fake actions: ``step`` advances the memory."""

    def __init__(self, strategy="adaptive", *, rotating=True, options=OPTIONS, rule=None,
                 actions=None):
        self.actions = actions or FakeActions(rotating=rotating)
        self.strategy = Strategy.named(strategy)
        self.options = options
        self.rule = rule or (SPHERE if self.actions.obj.rotating else BLOCK)
        self.memory = initial_memory(self.actions, APPROACH)

    def measure(self, t, *, arm_goal_id=0, arm_done=False, arm_v=None, s=None, p=None,
                contact=None, served=0, est=NO_ESTIMATE, tracking_error=None) -> Measurements:
        return Measurements(
            t=t, arm_q=Q_START.copy(), arm_v=np.zeros(7) if arm_v is None else np.asarray(arm_v),
            arm_goal_id=arm_goal_id, arm_done=arm_done,
            state_function=states() if s is None else s,
            p_BC_commanded=np.zeros(15) if p is None else p,
            in_contact=contacts() if contact is None else contact,
            served_request=served, estimate=est, tracking_error=tracking_error)

    def step(self, t, **inputs):
        self.memory = advance(self.memory, self.measure(t, **inputs), self.actions,
                              self.strategy, self.options, self.rule)
        return self.memory

    def arm_settled(self) -> dict:
        """Inputs of an arm that has served the last goal and rests."""
        return dict(arm_goal_id=self.memory.arm_goal.goal_id, arm_done=True)

    def at_starts(self, lines=None, probe=None) -> np.ndarray:
        probe = self.memory.probing if probe is None else probe
        return tips(self.actions.line_start_tips(self.memory.lines if lines is None else lines,
                                                 probe))

    def at_ends(self) -> np.ndarray:
        return tips(self.actions.line_end_tips(self.memory.lines, self.memory.probing))

    def at_open(self, lines=None, probe=None, offset=(0.0, 0.0, 0.0)) -> np.ndarray:
        """The commanded fingers of ``lines`` (default: the memory's; the probe finger too when
        ``probe``, default: the memory's ``probing``) at their open-hand tips (+ offset)."""
        probe = self.memory.probing if probe is None else probe
        return tips(self.actions.open_tips(self.memory.lines if lines is None else lines, probe),
                    offset)

    # --- reaching a phase through the real transitions

    def to_pregrasp(self, t=1.0):
        self.step(t, **self.arm_settled())
        assert self.memory.phase is Phase.PREGRASP
        return self.memory

    def settle(self, t0, s=ALL_CONTACT, **inputs):
        """The given states from t0 on, long enough to settle."""
        self.step(t0, s=s, **inputs)
        return self.step(t0 + self.options.settle_s + 0.05, s=s, **inputs)

    def to_estimate(self, t0=2.0):
        self.to_pregrasp()
        self.settle(t0)
        assert self.memory.phase is Phase.ESTIMATE
        return self.memory

    def answer(self, t, est):
        """The estimator has served the current request with ``est``."""
        return self.step(t, served=self.memory.request.request_id, est=est)

    def to_grasp(self, t0=2.0):
        if self.strategy.adaptive:
            self.to_estimate(t0)
            self.answer(t0 + 0.3, estimate())
        else:
            self.to_pregrasp()
            self.settle(t0)
        assert self.memory.phase is Phase.GRASP
        return self.memory

    def to_lift(self, t0=2.0):
        self.to_grasp(t0)
        self.step(self.memory.phase_start + self.options.grasp_settle_s + 0.05, s=ALL_GRASP,
                  contact=HOLDING)
        assert self.memory.phase is Phase.LIFT
        return self.memory

    def to_hold(self, t0=2.0):
        self.to_lift(t0)
        self.step(self.memory.phase_start + 1.0, contact=HOLDING, **self.arm_settled())
        assert self.memory.phase is Phase.HOLD
        return self.memory

    def to_shake(self, t0=2.0):
        self.to_hold(t0)
        self.step(self.memory.phase_start + self.options.hold_s + 0.05, contact=HOLDING,
                  **self.arm_settled())
        assert self.memory.phase is Phase.SHAKE
        return self.memory


def action_of(rule, error: PoseError, rotating: bool) -> str:
    return decide(rule, error, rotating=rotating).action


# The errors behind the three decisions, checked against the real rules.
SPHERE_NONE = estimate(0.0, 0.0)
SPHERE_FINGERS = estimate(0.018, 0.018)
SPHERE_ARM = estimate(0.045, 0.0)
BLOCK_NONE = estimate(0.0, 0.0, 0.0)
BLOCK_FINGERS = estimate(0.0, 0.012, 0.0)
BLOCK_ARM = estimate(0.0, 0.0, math.radians(30.0))
