"""Where to look next when the contacts do not fix the pose: the search pose.

A pre-grasp whose contacts cannot determine the pose error (too few of them, all on one face,
collinear) still tells something. Each contact lies on the object's surface; and each planned
finger that went its whole approach line and overtravel without a touch swept its fingertip
sphere through space the object does not occupy (a *swept path*). The search pose is the
smallest planar motion of the believed object that agrees with both: every contact on the
surface and every swept path clear of the solid. It is found by least squares over the free
components, with a weak pull towards no motion that picks the least assumption along the
directions the evidence leaves open, from a few starts (the evidence is not convex).

The grasp supervisor moves the hand by it (bounded, see
:class:`~adagrasp_drake.control.sequence_options.SequenceOptions`) and pre-grasps again, so that
the fingers that missed meet the object where the evidence says it can be. Everything is in the
believed object frame N_c (m, rad); the true pose never enters.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from adagrasp_drake.objects import ObjectModel
from adagrasp_drake.objects.pose import MAX_SHIFT, PoseError
from adagrasp_drake.sensing.input_checks import finite_vector, positive
from adagrasp_drake.sensing.pose_fit import length_scale

CLEARANCE = 1e-3
"""How far (m) a swept fingertip must stay from the searched pose's surface: about the contact
noise, so that a path that only grazed the object still counts as clear of it."""
PATH_SPACING = 2e-3
"""Largest gap (m) between the samples of a swept path."""
PRIOR_WEIGHT = 0.05
"""Weight of the pull towards no motion (per metre of shift; an angle counts by the section's
circumradius): small against a contact's signed distance, so that it only decides directions the
evidence leaves open."""
START_SHIFT = 0.010
"""Distance (m) of the shifted starts of the fit from no motion."""
START_TURN = math.radians(10.0)
"""Turn (rad) of the turned starts of the fit, where the turn is free."""


@dataclass(frozen=True, eq=False)
class SweptPath:
    """A fingertip that met nothing: its sphere's centre went from ``start`` to ``end`` (N_c,
    m) with ``radius`` (m). Raises ValueError naming the field for a point that is not a
    finite 3-vector or a radius that is not positive."""

    start: np.ndarray
    end: np.ndarray
    radius: float
    finger: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", finite_vector("SweptPath.start", self.start, "m"))
        object.__setattr__(self, "end", finite_vector("SweptPath.end", self.end, "m"))
        object.__setattr__(self, "radius", positive("SweptPath.radius", self.radius, "m"))

    def samples(self) -> np.ndarray:
        """Centre points along the path, at most :data:`PATH_SPACING` apart, (k, 3)."""
        length = float(np.linalg.norm(self.end - self.start))
        count = max(2, int(math.ceil(length / PATH_SPACING)) + 1)
        return self.start + np.linspace(0.0, 1.0, count)[:, None] * (self.end - self.start)


@dataclass(frozen=True)
class SearchPose:
    """The least motion (in N_c) agreeing with the contacts and the swept paths: ``error``;
    ``contact_rms`` (m), the contacts' RMS distance from its surface; ``intrusion`` (m), how deep
    the worst swept path still reaches into it (0: all clear)."""

    error: PoseError
    contact_rms: float
    intrusion: float

    def describe(self) -> str:
        e = self.error
        return (f"search pose ({e.dx * 1000:.1f}, {e.dy * 1000:.1f}) mm, "
                f"{math.degrees(e.dtheta):.1f} deg: contacts {self.contact_rms * 1000:.2f} mm "
                f"RMS off its surface, swept paths {self.intrusion * 1000:.2f} mm inside")


def search_pose(obj: ObjectModel, points: np.ndarray, paths: tuple[SweptPath, ...], *,
                turn: bool) -> SearchPose:
    """The :class:`SearchPose` of ``obj`` from contact ``points`` ((n, 3), N_c, m) and swept
    ``paths``; ``turn``: whether Δθ is free (else only Δx, Δy). Raises ValueError when there is
    neither a contact nor a path, or for points that are not (n, 3) finite."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    if not np.all(np.isfinite(points)):
        raise ValueError("search_pose: contact points must be finite")
    if len(points) == 0 and not paths:
        raise ValueError("search_pose needs at least one contact or swept path")
    free = (0, 1, 2) if turn and not obj.rotating else (0, 1)
    each = [p.samples() for p in paths]
    samples = np.vstack(each) if paths else np.zeros((0, 3))
    reach = np.concatenate([np.full(len(s), p.radius + CLEARANCE) for s, p in zip(each, paths)]
                           ) if paths else np.zeros(0)
    scale = np.array([1.0, 1.0, length_scale(obj)])[list(free)]

    def full(x: np.ndarray) -> PoseError:
        q = np.zeros(3)
        q[list(free)] = x
        return PoseError(*q)

    def residuals(x: np.ndarray) -> np.ndarray:
        X_ON = full(x).transform().inverse()
        on_surface = np.atleast_1d(obj.signed_distance(X_ON.multiply(points.T).T)
                                   ) if len(points) else np.zeros(0)
        clear = (np.atleast_1d(obj.signed_distance(X_ON.multiply(samples.T).T))
                 if len(samples) else np.zeros(0))
        return np.concatenate([on_surface, np.minimum(clear - reach, 0.0),
                               PRIOR_WEIGHT * scale * x])

    limit = np.array([MAX_SHIFT, MAX_SHIFT, obj.max_dtheta or math.pi])[list(free)]
    best = None
    for x0 in _starts(free):
        x0 = np.clip(x0, -0.99 * limit, 0.99 * limit)
        fit = least_squares(residuals, x0, bounds=(-limit, limit), x_scale=START_SHIFT / scale,
                            diff_step=1e-6)
        if best is None or fit.cost < best.cost - 1e-15:
            best = fit
    r = residuals(best.x)
    on_surface, clear = r[:len(points)], r[len(points):len(points) + len(samples)]
    return SearchPose(full(best.x),
                      float(np.sqrt(np.mean(on_surface**2))) if len(points) else 0.0,
                      float(-np.min(clear, initial=0.0)))


def _starts(free: tuple[int, ...]) -> list[np.ndarray]:
    """No motion, then shifts of :data:`START_SHIFT` in eight directions (each also turned by
    ±:data:`START_TURN` when the turn is free)."""
    starts = [np.zeros(len(free))]
    turns = (0.0, START_TURN, -START_TURN) if len(free) == 3 else (0.0,)
    for k in range(8):
        a = k * math.pi / 4
        for turn in turns:
            starts.append(np.array([START_SHIFT * math.cos(a), START_SHIFT * math.sin(a),
                                    turn][:len(free)]))
    return starts


def observe_lines(obj: ObjectModel, lines, fingers, true: PoseError, overtravel: float,
                  radius: float) -> tuple[np.ndarray, tuple[SweptPath, ...]]:
    """What fingertips (spheres of ``radius``, m) moving along approach ``lines`` (N frame, one
    per finger of ``fingers``) and ``overtravel`` (m) past them meet of ``obj`` moved by
    ``true``: the first surface point each one touches ((n, 3), N, m; found on a 0.05 mm grid)
    and the swept path of each that touches nothing. For synthetic evidence in tests and
    benchmarks; the strategy itself only ever sees the sensors."""
    X_ON = true.transform().inverse()
    points, paths = [], []
    for finger, line in zip(fingers, lines):
        d, tip = np.asarray(line.d, float), np.asarray(line.tip, float)
        start, end = tip - line.s * d, tip + overtravel * d
        count = max(2, int(math.ceil(np.linalg.norm(end - start) / 5e-5)) + 1)
        centres = start + np.linspace(0.0, 1.0, count)[:, None] * (end - start)
        hit = np.flatnonzero(obj.signed_distance(X_ON.multiply(centres.T).T) <= radius)
        if len(hit):
            surface, _ = obj.closest_surface_point(X_ON.multiply(centres[hit[0]]))
            points.append(true.transform().multiply(surface))
        else:
            paths.append(SweptPath(start, end, radius, finger))
    return np.reshape(points, (-1, 3)), tuple(paths)
