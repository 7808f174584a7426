"""The typed values that flow between the grasp diagram's systems, one definition each.

* :class:`HandCommand`: supervisor -> finger controller (``hand_command`` -> ``command``);
* :class:`ArmGoal`: supervisor -> arm controller (``arm_goal`` -> ``goal``);
* :class:`EstimateRequest`: supervisor -> pose estimator (``estimate_request`` -> ``request``);
* :data:`NO_ESTIMATE`: the estimator's ``estimate`` before it has answered a request;
* :class:`Phase`: the supervisor's phase; its :attr:`Phase.index` is the numeric ``phase`` output
  the trial's logger records.

Every port carrying one of these has a value from the start (``HandCommand()``, ``ArmGoal()``,
``EstimateRequest()``, ``NO_ESTIMATE``: nothing asked, nothing known), so no consumer tests for
None. They live here, below the systems, so that the supervisor, the controllers and the
estimator share them without importing one another.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from adagrasp_drake.control.finger_control import FingerCommand
from adagrasp_drake.objects.pose import PoseError
from adagrasp_drake.robot import hand
from adagrasp_drake.robot.arm_motion import MAX_JOINT_SPEED
from adagrasp_drake.robot.joints import ARM_JOINTS
from adagrasp_drake.sensing.estimation import COMPONENTS, PoseErrorEstimate


class HandCommand:
    """One :class:`FingerCommand` per finger of ``hand.FINGERS``; fingers left out idle.

    Raises ValueError for an unknown finger name or a value that is not a FingerCommand.
    """

    def __init__(self, fingers: Mapping[str, FingerCommand] | None = None):
        fingers = dict(fingers or {})
        unknown = [f for f in fingers if f not in hand.FINGERS]
        if unknown:
            raise ValueError(f"hand command: unknown fingers {unknown}; expected {hand.FINGERS}")
        for f, c in fingers.items():
            if not isinstance(c, FingerCommand):
                raise ValueError(f"hand command for {f} must be a FingerCommand, got {c!r}")
        self.fingers = {f: fingers.get(f, FingerCommand()) for f in hand.FINGERS}

    def __getitem__(self, finger: str) -> FingerCommand:
        return self.fingers[finger]

    def replace(self, **fingers: FingerCommand) -> HandCommand:
        """A copy with the given fingers' commands replaced."""
        return HandCommand({**self.fingers, **fingers})


@dataclass(frozen=True)
class ArmGoal:
    """A motion request: ``goal_id`` (increase it for every new motion) and joint-angle
    ``waypoints`` (K rows of one angle per arm joint, rad, in ``ARM_JOINTS`` order; the first is
    the start of the motion's path after the current commanded position), the peak joint speed
    (rad/s) and the shortest duration (s) of the motion. ``ArmGoal()`` (id 0, no waypoints) asks
    for no motion. Raises ValueError unless the waypoints are finite rows of that width."""

    goal_id: int = 0
    waypoints: np.ndarray = field(default_factory=lambda: np.zeros((0, len(ARM_JOINTS))))
    max_speed: float = MAX_JOINT_SPEED
    min_duration: float = 0.0

    def __post_init__(self):
        q = np.atleast_2d(np.asarray(self.waypoints, dtype=float))
        if q.shape[1] != len(ARM_JOINTS) or not np.all(np.isfinite(q)):
            raise ValueError(f"ArmGoal.waypoints must be finite rows of {len(ARM_JOINTS)} joint "
                             f"angles, got shape {q.shape}")
        object.__setattr__(self, "waypoints", q)


@dataclass(frozen=True)
class EstimateRequest:
    """Ask the pose estimator to fit the pose error to the contacts now.

    ``request_id`` counts the requests (the estimator answers each new id once; 0 asks for
    nothing); ``components`` is one of :data:`~adagrasp_drake.sensing.estimation.COMPONENTS`
    (``"all"``, or the paper's two stages ``"angle"`` then ``"position"``); ``compensated`` is the
    error the arm has already compensated (m, rad), so that the fit starts from, and the position
    stage holds the angle of, the pose the strategy now believes in; ``swept`` holds the
    :class:`~adagrasp_drake.sensing.search.SweptPath` of each finger that went its whole line
    without a touch (in the believed frame N_c), where the object is not.
    """

    request_id: int = 0
    components: str = "all"
    compensated: PoseError = PoseError()
    swept: tuple = ()

    def __post_init__(self):
        if self.components not in COMPONENTS:
            raise ValueError(f"EstimateRequest.components must be one of {', '.join(COMPONENTS)}, "
                             f"got {self.components!r}")


NO_ESTIMATE = PoseErrorEstimate(0.0, 0.0, 0.0, 0.0, (), (), False, "no estimate")
"""The estimator's answer before it has served a request: invalid, every number 0."""


class Phase(Enum):
    """The supervisor's phases (:mod:`adagrasp_drake.control.grasp_sequence`), in the order of
    their :attr:`index`. The value is the phase's name in trial results and golden files."""

    APPROACH = "approach"
    PREGRASP = "pregrasp"
    ESTIMATE = "estimate"
    RETRACT = "retract"
    ARM_COMPENSATION = "arm_compensation"
    FINGER_COMPENSATION = "finger_compensation"
    GRASP = "grasp"
    LIFT = "lift"
    HOLD = "hold"
    SHAKE = "shake"
    SUCCESS = "success"
    FAILED = "failed"

    @property
    def index(self) -> int:
        """The number the ``phase`` port outputs and the logs hold: the place in this order."""
        return _PHASES.index(self)

    @classmethod
    def at(cls, index: int) -> Phase:
        """The phase numbered ``index``; raises IndexError outside ``[0, len(Phase))``."""
        if not 0 <= index < len(_PHASES):
            raise IndexError(f"phase index must be in [0, {len(_PHASES) - 1}], got {index}")
        return _PHASES[index]


_PHASES = tuple(Phase)
