"""Kinematics of one finger in its base frame B, with the distal joint folded into the middle one.

A finger has three degrees of freedom ``q = (abduction, proximal, middle)``; the distal joint angle
equals the middle one. The point we track is the fingertip centre (frame ``{finger}_tip``): the
centre of the rounded tip, ``hand.DISTAL_LENGTH`` past the distal axis. The frames and signs are
those of :mod:`adagrasp_drake.robot.hand`: abduction about +x_B, flexion about the link +y,
stretched along +z_B.

In the finger's flexion plane (abduction 0) with ``φ1 = q1``, ``φ2 = q1 + q2``, ``φ3 = q1 + 2 q2``:
``u = Σ L_k sin φ_k`` (towards +x) and ``w = Σ L_k cos φ_k`` (along +z); abduction then turns the
plane about x: ``p_B = (u, -w sin a, w cos a)``. The distance from the base depends only on ``q2``
and is monotonic on the middle joint's range, so inverse kinematics has a closed form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from adagrasp_drake.robot import hand


class UnreachableError(ValueError):
    """A fingertip target outside the finger's workspace (joint limits included)."""


@dataclass(frozen=True)
class FingerKinematics:
    """Link lengths (m) and joint limits (rad, as (lower, upper)) of one finger."""

    l1: float = hand.PROXIMAL_LENGTH
    l2: float = hand.MIDDLE_LENGTH
    l3: float = hand.DISTAL_LENGTH
    abduction_limits: tuple[float, float] = hand.ABDUCTION_LIMITS
    proximal_limits: tuple[float, float] = hand.PROXIMAL_LIMITS
    middle_limits: tuple[float, float] = hand.MIDDLE_LIMITS

    @property
    def lower(self) -> np.ndarray:
        return np.array([self.abduction_limits[0], self.proximal_limits[0], self.middle_limits[0]])

    @property
    def upper(self) -> np.ndarray:
        return np.array([self.abduction_limits[1], self.proximal_limits[1], self.middle_limits[1]])

    def within_limits(self, q, tol: float = 1e-9) -> bool:
        """Whether the three joint angles ``q`` (rad) lie inside the limits (± ``tol``)."""
        q = np.asarray(q, dtype=float)
        return bool(np.all(q >= self.lower - tol) and np.all(q <= self.upper + tol))

    def _plane(self, q1: float, q2: float) -> tuple[float, float]:
        p2, p3 = q1 + q2, q1 + 2 * q2
        u = self.l1 * math.sin(q1) + self.l2 * math.sin(p2) + self.l3 * math.sin(p3)
        w = self.l1 * math.cos(q1) + self.l2 * math.cos(p2) + self.l3 * math.cos(p3)
        return u, w

    def forward(self, q) -> np.ndarray:
        """Fingertip centre ``p_B`` (m) for joint angles ``q = (a, q1, q2)`` (rad)."""
        a, q1, q2 = _three(q, "q")
        u, w = self._plane(q1, q2)
        return np.array([u, -w * math.sin(a), w * math.cos(a)])

    def joint_points(self, q) -> np.ndarray:
        """Base, middle axis, distal axis and fingertip centre in B for each row of ``q``.

        ``q`` is (N, 3) rad; returns (N, 4, 3) m. Vectorised, for checking a whole finger (its
        links too) against an object along a motion.
        """
        q = np.atleast_2d(np.asarray(q, dtype=float))
        a, q1, q2 = q[:, 0], q[:, 1], q[:, 2]
        phis = np.stack([q1, q1 + q2, q1 + 2 * q2], axis=1)
        lengths = np.array([self.l1, self.l2, self.l3])
        u = np.concatenate([np.zeros((len(q), 1)), np.cumsum(lengths * np.sin(phis), axis=1)], 1)
        w = np.concatenate([np.zeros((len(q), 1)), np.cumsum(lengths * np.cos(phis), axis=1)], 1)
        s, c = np.sin(a)[:, None], np.cos(a)[:, None]
        return np.stack([u, -w * s, w * c], axis=2)

    def jacobian(self, q) -> np.ndarray:
        """3x3 ``∂p_B/∂q`` (m/rad), the distal coupling included (middle column = q2 + q3)."""
        return np.array(self.jacobian_rows(q))

    def jacobian_rows(self, q) -> list[list[float]]:
        """:meth:`jacobian` as three rows of floats (for the controller's 3x3 arithmetic)."""
        a, q1, q2 = _three(q, "q")
        s1, c1 = math.sin(q1), math.cos(q1)
        s2, c2 = math.sin(q1 + q2), math.cos(q1 + q2)
        s3, c3 = math.sin(q1 + 2 * q2), math.cos(q1 + 2 * q2)
        l1, l2, l3 = self.l1, self.l2, self.l3
        w = l1 * c1 + l2 * c2 + l3 * c3
        du1 = w
        dw1 = -(l1 * s1 + l2 * s2 + l3 * s3)
        du2 = l2 * c2 + 2 * l3 * c3
        dw2 = -l2 * s2 - 2 * l3 * s3
        s, c = math.sin(a), math.cos(a)
        return [
            [0.0, du1, du2],
            [-w * c, -dw1 * s, -dw2 * s],
            [-w * s, dw1 * c, dw2 * c],
        ]

    def _reach(self, q2: float) -> float:
        """Distance of the fingertip centre from the base origin for middle angle ``q2``."""
        u, w = self._plane(0.0, q2)
        return math.hypot(u, w)

    def inverse(self, p_B) -> np.ndarray:
        """Joint angles ``(a, q1, q2)`` (rad) that put the fingertip centre at ``p_B`` (m).

        Closed form. Raises :class:`UnreachableError` naming the violated limit when no
        solution lies within the joint limits; never clamps.
        """
        x, y, z = _three(p_B, "p_B")
        # Abduction: the flexion plane contains the x axis and the point; keep w on the side
        # that gives an abduction angle within ±90°.
        w = math.copysign(math.hypot(y, z), z if z != 0.0 else 1.0)
        a = math.atan2(-y, z) if z >= 0 else math.atan2(y, -z)
        r = math.hypot(x, w)
        q2 = self._middle_angle_for_reach(r)
        u0, w0 = self._plane(0.0, q2)
        q1 = math.remainder(math.atan2(x, w) - math.atan2(u0, w0), 2 * math.pi)
        names = ("abduction", "proximal", "middle")
        limits = (self.abduction_limits, self.proximal_limits, self.middle_limits)
        for value, (lo, hi), name in zip((a, q1, q2), limits, names):
            if not lo - 1e-9 <= value <= hi + 1e-9:
                raise UnreachableError(
                    f"fingertip target {np.round([x, y, z], 5).tolist()} m needs the {name} "
                    f"joint at {math.degrees(value):.2f} deg, outside [{math.degrees(lo):.1f}, "
                    f"{math.degrees(hi):.1f}] deg"
                )
        # Clamped only to remove the 1e-9 rounding margin.
        return np.array([min(max(value, lo), hi) for value, (lo, hi) in zip((a, q1, q2), limits)])

    def inverse_many(self, p_B) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`inverse` of each row of ``p_B`` ((N, 3), m) at once: the joint angles (N, 3)
        (rad; NaN rows where unreachable) and whether each row is reachable (N,). The same
        closed form, vectorised, for sweeping a finger along a path."""
        x, y, z = np.asarray(p_B, dtype=float).reshape(-1, 3).T
        sign = np.where(z >= 0.0, 1.0, -1.0)
        a = np.arctan2(-sign * y, sign * z)
        w = sign * np.hypot(y, z)
        r = np.hypot(x, w)
        l1, l2, l3 = self.l1, self.l2, self.l3
        qa, qb = 4 * l1 * l3, 2 * (l1 * l2 + l2 * l3)
        qc = l1 * l1 + l2 * l2 + l3 * l3 - 2 * l1 * l3 - r * r
        c = (-qb + np.sqrt(np.maximum(qb * qb - 4 * qa * qc, 0.0))) / (2 * qa)
        q2 = np.arccos(np.clip(c, -1.0, 1.0))
        u0 = l2 * np.sin(q2) + l3 * np.sin(2 * q2)
        w0 = l1 + l2 * np.cos(q2) + l3 * np.cos(2 * q2)
        q1 = np.arctan2(x, w) - np.arctan2(u0, w0)
        q1 -= 2.0 * np.pi * np.round(q1 / (2.0 * np.pi))
        q = np.column_stack([a, q1, q2])
        r_max, r_min = _reach_range(self)
        ok = (r >= r_min - 1e-12) & (r <= r_max + 1e-12)
        ok &= np.all((q >= self.lower - 1e-9) & (q <= self.upper + 1e-9), axis=1)
        q = np.clip(q, self.lower, self.upper)
        q[~ok] = np.nan
        return q, ok

    def _middle_angle_for_reach(self, r: float) -> float:
        """The middle angle in its range whose reach is ``r``: a quadratic in cos(q2)."""
        lo, hi = self.middle_limits
        r_max, r_min = _reach_range(self)
        if not r_min - 1e-12 <= r <= r_max + 1e-12:
            raise UnreachableError(
                f"fingertip target at {r * 1000:.2f} mm from the finger base; reachable "
                f"distances are [{r_min * 1000:.2f}, {r_max * 1000:.2f}] mm"
            )
        l1, l2, l3 = self.l1, self.l2, self.l3
        # r^2 = l1^2 + l2^2 + l3^2 + 2 (l1 l2 + l2 l3) c + 2 l1 l3 (2 c^2 - 1)
        qa = 4 * l1 * l3
        qb = 2 * (l1 * l2 + l2 * l3)
        qc = l1 * l1 + l2 * l2 + l3 * l3 - 2 * l1 * l3 - r * r
        c = (-qb + math.sqrt(max(qb * qb - 4 * qa * qc, 0.0))) / (2 * qa)
        return min(max(math.acos(min(max(c, -1.0), 1.0)), lo), hi)

    def is_reachable(self, p_B) -> bool:
        """Whether the fingertip centre can be placed at ``p_B`` (m) within the joint limits."""
        try:
            self.inverse(p_B)
        except UnreachableError:
            return False
        return True


@lru_cache(maxsize=None)
def _reach_range(kinematics: FingerKinematics) -> tuple[float, float]:
    """(largest, smallest) distance of the fingertip centre from the base, m."""
    lo, hi = kinematics.middle_limits
    return kinematics._reach(lo), kinematics._reach(hi)


def _three(v, field: str) -> tuple[float, float, float]:
    """``v`` as three finite Python floats (their arithmetic is cheaper than numpy scalars')."""
    if type(v) is np.ndarray and v.shape == (3,) and v.dtype == float:
        x, y, z = v.tolist()
        if math.isfinite(x) and math.isfinite(y) and math.isfinite(z):
            return x, y, z
        raise ValueError(f"{field} must be 3 finite numbers, got {v!r}")
    arr = np.asarray(v, dtype=float).reshape(-1)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{field} must be 3 finite numbers, got {v!r}")
    x, y, z = arr.tolist()
    return x, y, z


FINGER = FingerKinematics()
"""The kinematics shared by all five (identical) fingers of the hand."""

SCREEN_SAMPLES = 4001
"""Middle-joint samples of the vectorised workspace test's reach table."""
SCREEN_ANGLE_MARGIN = 1e-3
SCREEN_REACH_MARGIN = 1e-6
"""Targets this close (rad, m) to a joint or reach limit go to the exact ``is_reachable``."""


class WorkspaceScreen:
    """``FingerKinematics.is_reachable`` for many fingertip-centre targets at once.

    The nearest-reachable-point search tests hundreds of candidates; one ``is_reachable`` call costs
    about 20 µs, which would dominate a compensated map. This follows the geometry of the
    closed-form inverse kinematics (the abduction plane through the target, the reach fixing the
    middle joint, then the proximal joint) with the middle joint's reach and phase taken from a
    table of :meth:`FingerKinematics.joint_points` (the phase as a function of reach is interpolated
    to within 1e-4 rad; near full stretch it goes like a square root). Targets within
    :data:`SCREEN_ANGLE_MARGIN` rad or :data:`SCREEN_REACH_MARGIN` m of a limit are decided by
    the exact ``is_reachable`` itself, so the answer is always the exact one.
    """

    def __init__(self, kinematics: FingerKinematics, samples: int = SCREEN_SAMPLES):
        self._kinematics = kinematics
        lo, hi = kinematics.middle_limits
        q2 = np.linspace(lo, hi, samples)
        zeros = np.zeros(samples)
        tip = kinematics.joint_points(np.column_stack([zeros, zeros, q2]))[:, 3]
        reach = np.hypot(tip[:, 0], tip[:, 2])  # decreasing in q2
        self._reach = reach[::-1].copy()
        self._phase = np.arctan2(tip[:, 0], tip[:, 2])[::-1].copy()

    def _clearance(self, p_B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The smallest joint-angle clearance to a limit (rad; < 0 outside) and reach clearance
        (m) of each row of ``p_B``."""
        x, y, z = p_B.T
        sign = np.where(z >= 0.0, 1.0, -1.0)  # keep the abduction within ±90°, as the inverse does
        a = np.arctan2(-sign * y, sign * z)
        w = sign * np.hypot(y, z)
        r = np.hypot(x, w)
        q1 = np.arctan2(x, w) - np.interp(r, self._reach, self._phase)
        q1 -= 2.0 * np.pi * np.round(q1 / (2.0 * np.pi))
        (a_lo, a_hi), (p_lo, p_hi) = (
            self._kinematics.abduction_limits, self._kinematics.proximal_limits
        )
        angle = np.minimum(np.minimum(a - a_lo, a_hi - a), np.minimum(q1 - p_lo, p_hi - q1))
        return angle, np.minimum(r - self._reach[0], self._reach[-1] - r)

    def reachable(self, p_B: np.ndarray) -> np.ndarray:
        """(N,) ``self._kinematics.is_reachable`` of each row of ``p_B`` (N, 3; m, base frame B)."""
        p_B = np.asarray(p_B, dtype=float).reshape(-1, 3)
        angle, reach = self._clearance(p_B)
        inside = (angle > SCREEN_ANGLE_MARGIN) & (reach > SCREEN_REACH_MARGIN)
        outside = (angle < -SCREEN_ANGLE_MARGIN) | (reach < -SCREEN_REACH_MARGIN)
        for i in np.flatnonzero(~inside & ~outside):
            inside[i] = self._kinematics.is_reachable(p_B[i])
        return inside




@lru_cache(maxsize=1)
def _finger_screen() -> WorkspaceScreen:
    return WorkspaceScreen(FINGER)


def reachable_many(p_B) -> np.ndarray:
    """(N,) :meth:`FingerKinematics.is_reachable` of :data:`FINGER` for each row of ``p_B``
    (N x 3, m, base frame B), vectorised (see :class:`WorkspaceScreen`)."""
    return _finger_screen().reachable(p_B)
