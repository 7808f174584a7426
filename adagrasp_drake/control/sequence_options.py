"""The grasp sequence's options: the ``sequence`` section of a scenario file.

A module of its own without ``from __future__ import annotations``: the scenario's type checks
and ``yaml_load_typed`` read the fields' real types.
"""

from dataclasses import dataclass

from adagrasp_drake.robot.approach import APPROACH_HEIGHT


@dataclass
class SequenceOptions:
    """The supervisor's phases: motions, dwell times and timeouts (s).

    The arm starts with the palm ``approach_height_mm`` above its pre-grasp pose and the hand
    open. The palm moves at a mean ``palm_speed_mm_s`` (approach, compensation, lift). After the
    grasp the arm lifts the palm ``lift_mm``, holds ``hold_s``, then shakes it ``shake_mm``
    sideways and back at a mean ``shake_speed_mm_s``; the object must stay in the hand.
    ``settle_s``: how long every finger's state must stay unchanged before the pre-grasp counts
    as complete. ``max_arm_compensations`` bounds the move-the-arm-and-grasp-again loop.
    When the contacts cannot determine the pose, the arm searches: it moves the hand towards the
    search pose, at most ``max_search_step_mm`` per move, at most ``max_search_moves`` times.
    ``max_pregrasp_push_mm`` is the judge's, not the supervisor's: a trial whose object moved
    further than this before the grasp fails with ``pushed`` (3 mm, the estimation accuracy the
    paper reports: a larger push leaves the estimate stale).
    """

    approach_height_mm: float = APPROACH_HEIGHT * 1000.0
    palm_speed_mm_s: float = 60.0
    lift_mm: float = 100.0
    hold_s: float = 1.0
    shake_mm: float = 20.0
    shake_speed_mm_s: float = 150.0
    settle_s: float = 0.1
    grasp_settle_s: float = 0.5
    max_arm_compensations: int = 2
    max_search_moves: int = 2
    max_search_step_mm: float = 15.0
    max_pregrasp_push_mm: float = 3.0
    approach_timeout_s: float = 5.0
    pregrasp_timeout_s: float = 12.0
    estimate_timeout_s: float = 0.5
    retract_timeout_s: float = 6.0
    arm_compensation_timeout_s: float = 5.0
    grasp_timeout_s: float = 3.0
    lift_timeout_s: float = 5.0
    shake_timeout_s: float = 3.0
