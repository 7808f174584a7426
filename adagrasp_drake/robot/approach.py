"""How the hand comes down and the fingers reach, touch and squeeze: the one home of these defaults.

The finger command, the grasp actions, the scenario's options (in mm there, SI units here) and
the kinematic grasp of the quality maps all take them from here, so that the maps sweep the
fingers from the posture, along the path and as far as the controller drives them.
"""

import math
from dataclasses import dataclass, fields

import numpy as np

from adagrasp_drake.robot import hand
from adagrasp_drake.robot.finger_kinematics import FINGER

APPROACH_HEIGHT = 0.060
"""How far above its planned pose the palm starts and comes straight down from, m."""

OPEN_FLEX = 0.03
"""How far the open hand's proximal and middle joints stay flexed from their lower limits, rad:
a finger held exactly straight sits on the edge of its workspace, where the measured joints
(a hair past the limit) have no inverse kinematics. Each 0.01 rad costs a fingertip about 1.7 mm
of clearance from the object."""
OPEN_JOINTS = (0.0, hand.PROXIMAL_LIMITS[0] + OPEN_FLEX, hand.MIDDLE_LIMITS[0] + OPEN_FLEX)
"""Abduction, proximal, middle angles (rad) of the open hand: nearly straight fingers."""
OPEN_TIP = FINGER.forward(np.array(OPEN_JOINTS))
"""A finger's fingertip centre in the open hand, in its base frame (m; the same for all)."""


@dataclass(frozen=True)
class FingerApproach:
    """The pre-grasp and grasp motion of the fingers (SI units).

    ``contact_force`` (N): the force a finger holds once it touches in the pre-grasp, at most (a
    finger low on a tall, light object gets less, see
    :func:`~adagrasp_drake.control.finger_control.default_contact_force`), and at least
    ``min_contact_force`` (N; a noisy sensor needs more to keep reporting the touch).
    ``approach_speed`` (m/s): along the approach line, where a touch can come (at 4 mm/s the touch
    peaks near 0.1 N on a welded block, at 10 mm/s at 0.2-0.3 N; 8 mm/s moved the object in the
    paper's four experiments no more than 4 mm/s did and cut their simulated time by 10-25 %, see
    docs/method.md); ``lead_speed`` (m/s): from the open hand to the line's start and back in a
    retraction. ``overtravel`` (m): how far past the expected contact a finger goes before it counts
    as missed; ``refined_overtravel`` (m) the same in a pre-grasp aimed by an estimate (after a
    finger or arm compensation), whose error is a few millimetres, not the workspace's 20: a
    shorter miss keeps the fingers that did touch from pressing a free object on for seconds.
    ``grasp_force_scale`` multiplies the planned grasp forces (which already hold twice
    the weight), each then at least ``min_grasp_force`` (N).
    """

    contact_force: float = 0.1
    min_contact_force: float = 0.05
    approach_speed: float = 0.008
    lead_speed: float = 0.025
    overtravel: float = 0.030
    refined_overtravel: float = 0.010
    grasp_force_scale: float = 1.5
    min_grasp_force: float = 1.0

    def __post_init__(self):
        check_positive(self, "finger approach", may_be_zero=("min_grasp_force",))


def check_positive(config, what: str, may_be_zero: tuple[str, ...] = ()) -> None:
    """Raise ValueError naming the first field of the dataclass ``config`` that is not a finite
    number > 0 (>= 0 for the fields in ``may_be_zero``); ``what`` names the config."""
    for f in fields(config):
        value = getattr(config, f.name)
        zero = f.name in may_be_zero
        if not (isinstance(value, (int, float)) and math.isfinite(value)
                and (value >= 0 if zero else value > 0)):
            raise ValueError(f"{what} {f.name} must be a finite number {'>= 0' if zero else '> 0'}"
                             f", got {value!r}")
