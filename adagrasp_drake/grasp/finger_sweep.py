"""Finger sweeps: where a finger's links pass in a pre-grasp, as the controller drives them.

The finger controller (:mod:`adagrasp_drake.control.finger_control`) takes a fingertip from the
open hand (:data:`~adagrasp_drake.robot.approach.OPEN_JOINTS`) to the start of its approach line
by a linear joint motion (the lead leg), then straight along the line through the expected
contact and on by the overtravel; a target outside the workspace stops it where it is. A finger
is three capsules: the proximal and middle links (radius ``hand.LINK_RADIUS``) and the distal
link with the rounded fingertip (``hand.FINGERTIP_RADIUS``, the tactile part), on the spines
between the joint points of :meth:`FingerKinematics.joint_points`. This module samples that path
every :data:`SWEEP_STEP` of fingertip travel and each spine every :data:`SPINE_SPACING` or less,
so a caller finds the first sample at which a capsule meets an object as the first sample at
which a spine point comes within its radius (a sphere chain under-reaches a capsule by at most
``spacing^2 / (8 r)``: 0.3 mm for the fingertip). Everything is in the finger's base frame B, m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adagrasp_drake.robot import hand
from adagrasp_drake.robot.approach import OPEN_JOINTS, OPEN_TIP
from adagrasp_drake.robot.finger_kinematics import FINGER

SWEEP_STEP = 0.0005
"""Fingertip travel between the samples of a sweep, m."""
SPINE_SPACING = 0.005
"""Largest spacing of the points on a capsule's spine, m."""
ON_LINE = 5e-4
"""A fingertip this close to its line (m), ahead of the line's start, goes straight along it
(the controller's rule: no lead leg)."""

_LENGTHS = (hand.PROXIMAL_LENGTH, hand.MIDDLE_LENGTH, hand.DISTAL_LENGTH)
_RADII = (hand.LINK_RADIUS, hand.LINK_RADIUS, hand.FINGERTIP_RADIUS)
_COUNTS = tuple(max(2, math.ceil(length / SPINE_SPACING) + 1) for length in _LENGTHS)
SPINE_FRACTIONS = tuple(np.linspace(0.0, 1.0, n) for n in _COUNTS)
RADII = np.concatenate([np.full(n, r) for n, r in zip(_COUNTS, _RADII)])
"""The radius of each spine point of :func:`capsule_points` (proximal, middle, then distal)."""
IS_TIP = np.concatenate([np.full(n, k == 2) for k, n in enumerate(_COUNTS)])
"""Which spine points belong to the fingertip capsule (the one that senses a touch)."""


@dataclass(frozen=True, eq=False)
class Sweep:
    """A sampled pre-grasp path of one finger: joint angles ``q`` (T, 3) rad and fingertip
    centres ``tips`` (T, 3) m, in order; ``lead`` of them on the lead leg; ``blocked``: the path
    stops early because its next target lies outside the workspace."""

    q: np.ndarray
    tips: np.ndarray
    lead: int
    blocked: bool


_COARSE = np.linspace(0.0, 1.0, 33)
"""Fractions of a lead leg at which its arc length is measured, to space its samples."""


def _samples(length: float) -> np.ndarray:
    """Fractions 0..1 of a leg of ``length`` m, at most :data:`SWEEP_STEP` apart."""
    return np.linspace(0.0, 1.0, max(2, math.ceil(length / SWEEP_STEP) + 1))


def sweep(start_tip, direction, length: float) -> Sweep:
    """The path of a fingertip centre from the open hand to ``start_tip`` (the line's start, B, m)
    and on along the unit ``direction`` for ``length`` m, as the controller drives it.

    The lead leg is linear in the joints from :data:`OPEN_JOINTS` to the start's inverse
    kinematics, sampled by its arc length (straight in space, stopping at the workspace edge, if
    the start is unreachable); it is skipped when the open tip already lies on the line ahead of
    its start.
    """
    start_tip = np.asarray(start_tip, float)
    direction = np.asarray(direction, float)
    along = float(np.dot(OPEN_TIP - start_tip, direction))
    off_line = float(np.linalg.norm(OPEN_TIP - start_tip - along * direction))
    if off_line < ON_LINE and along >= 0.0:
        start_tip, length = OPEN_TIP, length - along
        lead_q = np.zeros((0, 3))
    else:
        q_start, ok = FINGER.inverse_many(start_tip[None])
        q_open = np.asarray(OPEN_JOINTS)
        if ok[0]:
            leg = q_open + _COARSE[:, None] * (q_start[0] - q_open)
            arc = float(np.linalg.norm(np.diff(_tips(leg), axis=0), axis=1).sum())
            lead_q = q_open + _samples(arc)[:-1, None] * (q_start[0] - q_open)
        else:
            lam = _samples(float(np.linalg.norm(start_tip - OPEN_TIP)))[:-1, None]
            lead_q, blocked = _reachable_prefix(OPEN_TIP + lam * (start_tip - OPEN_TIP))
            if blocked:
                return Sweep(lead_q, _tips(lead_q), len(lead_q), True)
    length = max(length, 0.0)
    line = start_tip + _samples(length)[:, None] * (length * direction)
    line_q, blocked = _reachable_prefix(line)
    q = np.vstack([lead_q, line_q])
    return Sweep(q, _tips(q), len(lead_q), blocked)


def _reachable_prefix(tips: np.ndarray) -> tuple[np.ndarray, bool]:
    """The joint angles of ``tips`` up to the first unreachable one, and whether there was one."""
    q, ok = FINGER.inverse_many(tips)
    stop = len(ok) if ok.all() else int(np.argmin(ok))
    return q[:stop], stop < len(ok)


def _tips(q: np.ndarray) -> np.ndarray:
    return FINGER.joint_points(q)[:, 3] if len(q) else np.zeros((0, 3))


def capsule_points(q) -> np.ndarray:
    """Points on the spines of the finger's three capsules at each row of ``q`` ((T, 3) rad):
    (T, S, 3) m in B, in the order of :data:`RADII` and :data:`IS_TIP`."""
    joints = FINGER.joint_points(np.asarray(q, float).reshape(-1, 3))
    legs = [joints[:, k, None, :] + f[None, :, None] * (joints[:, k + 1] - joints[:, k])[:, None, :]
            for k, f in enumerate(SPINE_FRACTIONS)]
    return np.concatenate(legs, axis=1)


def open_hand_points() -> np.ndarray:
    """:func:`capsule_points` of a finger of the open hand, (S, 3) m in B."""
    return capsule_points(np.asarray(OPEN_JOINTS)[None])[0]
