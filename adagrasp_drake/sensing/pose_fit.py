"""What the pose-error fits of both shape families share: the problem and fit records, the pose
Jacobian of a signed distance, determinacy (rank and null space, named) and the choice among
candidate fits.

The unknowns are ``q = (dx, dy, dtheta)`` in the nominal object frame N (m, m, rad); a residual is a
contact's signed distance (m) from the model surface at ``q``. An angle is made comparable to a
shift by a length scale, the section's circumradius, before ranks are taken.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adagrasp_drake.objects import ObjectModel, Polygon

UNKNOWNS = ("dx", "dy", "dtheta")
"""The unknowns' names, as an undetermined component is reported."""
RANK_TOL = 1e-6
"""Singular values of the (length-scaled) Jacobian below this fraction of the largest are zero."""
_COLLINEAR_SPREAD = 1e-7
"""Contacts whose horizontal positions lie within this RMS distance (m) of a line are collinear."""
AMBIGUITY_MARGIN = 4.0
"""A fit whose cost (sum of squared residuals) exceeds the best one's by less than this many noise
variances explains the contacts as well: a likelihood ratio below e² under Gaussian noise."""
_NOISE_FLOOR_FRACTION = 0.1
"""Smallest contact noise std assumed when comparing fits, as a fraction of the outlier threshold
(which should be 3-4 noise stds): a residual estimate from few contacts is unreliable, and exact
contacts would make any tiny difference decisive."""


class Refusal(Exception):
    """Raised inside the fit when the contacts cannot determine the pose; carries the reason."""

    def __init__(self, reason: str, undetermined: tuple[str, ...] = ()) -> None:
        super().__init__(reason)
        self.reason = reason
        self.undetermined = undetermined


@dataclass(frozen=True, eq=False)
class Problem:
    """The contacts in the nominal object frame N and what is to be estimated."""

    obj: ObjectModel
    points: np.ndarray
    """(n, 3) contact points in N, m."""
    normals: np.ndarray
    """(n, 3) measured outward normals in N (zero rows where none was measured)."""
    has_normal: np.ndarray
    """(n,) bool."""
    free: tuple[int, ...]
    """Indices into (dx, dy, dtheta) of the unknowns."""
    threshold: float
    """Outlier threshold, m."""
    length: float
    """Length scale (m) that makes an angle comparable to a shift: the section's circumradius."""


@dataclass(frozen=True, eq=False)
class Fit:
    """A solution for a subset of the contacts."""

    q: np.ndarray
    """(dx, dy, dtheta) in N (m, m, rad); dtheta not yet wrapped."""
    residuals: np.ndarray
    """Exact signed distance (m) of each fitted contact from the fitted surface."""
    jacobian: np.ndarray
    """(n, 3) derivative of the residuals with respect to (dx, dy, dtheta)."""
    faces: tuple[int, ...] | None
    """Side face of each contact (cuboids and prisms), None for rotating bodies."""

    @property
    def cost(self) -> float:
        """Sum of squared residuals, m²."""
        return float(np.sum(self.residuals**2))


def length_scale(obj: ObjectModel) -> float:
    """The circumradius (m) of a polygonal section; 1 for rotating bodies (which have no angle)."""
    section = obj.cross_section(0.5 * obj.height)
    if isinstance(section, Polygon):
        return float(np.max(np.linalg.norm(section.vertices, axis=1)))
    return 1.0


def pose_jacobian(arm_xy: np.ndarray, normal_xy: np.ndarray) -> np.ndarray:
    """(n, 3) derivative of the signed distance of points with respect to (dx, dy, dtheta).

    ``arm_xy`` is each point relative to the object's origin and ``normal_xy`` the horizontal part
    of the outward normal there, both in the same axes: moving the object by ``d`` changes the
    distance by ``-n·d``, turning it by ``dθ`` about its origin by ``-(arm × n)_z dθ``.
    """
    moment = arm_xy[:, 0] * normal_xy[:, 1] - arm_xy[:, 1] * normal_xy[:, 0]
    return -np.column_stack([normal_xy, moment])


def check_not_collinear(points: np.ndarray, rotating: bool) -> None:
    """Refuse contacts whose horizontal positions lie on one line."""
    xy = points[:, :2] - points[:, :2].mean(axis=0)
    singular = np.linalg.svd(xy, compute_uv=False)
    if singular[-1] / math.sqrt(len(points)) >= _COLLINEAR_SPREAD:
        return
    if rotating:
        raise Refusal("the contacts are collinear in the horizontal plane: the circle centre is "
                      "undetermined (two mirror-image centres fit)", ("dx", "dy"))
    direction = np.linalg.svd(xy)[2][0]
    raise Refusal("the contacts are collinear in the horizontal plane, as when all are on one "
                  "face: neither the face nor the shift along it can be determined",
                  (describe_shift(direction),))


def wrap(theta: float, period: float) -> float:
    """``theta`` (rad) moved by whole periods into [-period/2, period/2]."""
    return float(theta - period * round(theta / period))


def _distinct(a: Fit, b: Fit, problem: Problem) -> bool:
    """True if two fits differ by more than the outlier threshold (angles scaled by the length)."""
    period = problem.obj.symmetry_period
    turn = 0.0 if period is None else wrap(a.q[2] - b.q[2], period)
    return bool(np.linalg.norm(a.q[:2] - b.q[:2]) > problem.threshold
                or abs(turn) * problem.length > problem.threshold)


def select(problem: Problem, fits: list[Fit]) -> Fit:
    """The best of several fits; refuses when distinct, determined fits explain the contacts alike.

    Only when the least-cost fit has every residual within the outlier threshold (else it goes on
    to outlier rejection) are the others compared with it: a fit whose cost is within
    :data:`AMBIGUITY_MARGIN` noise variances (:func:`noise_variance`) of the best explains the
    contacts as well. If one of those is rank-deficient, the contacts admit a continuum of poses
    and that fit is returned (the caller reports the undetermined direction); if one is a distinct
    pose, the contacts are ambiguous.
    """
    best = min(fits, key=lambda f: f.cost)
    if np.max(np.abs(best.residuals)) > problem.threshold:
        return best
    margin = AMBIGUITY_MARGIN * noise_variance(problem, best)
    alike = [f for f in fits if f.cost <= best.cost + margin]
    deficient = [f for f in alike if rank_of(problem, f) < len(problem.free)]
    if deficient:
        return min(deficient, key=lambda f: f.cost)
    others = [f for f in alike if _distinct(f, best, problem)]
    if others:
        raise Refusal(f"the contacts are ambiguous: {len(others) + 1} distinct poses fit them "
                      "about equally well")
    return best


def noise_variance(problem: Problem, fit: Fit) -> float:
    """The contact noise variance (m²) estimated from a fit's residuals, at least that of
    :data:`_NOISE_FLOOR_FRACTION` times the outlier threshold (and that without redundancy)."""
    redundancy = len(fit.residuals) - len(problem.free)
    estimate = fit.cost / redundancy if redundancy > 0 else 0.0
    return max(estimate, (_NOISE_FLOOR_FRACTION * problem.threshold) ** 2)


def scaled(jacobian: np.ndarray, free: tuple[int, ...], length: float) -> np.ndarray:
    """The Jacobian's columns ``free``, the angle's divided by ``length`` (all dimensionless)."""
    scale = np.array([1.0, 1.0, 1.0 / length])[list(free)]
    return jacobian * scale


def rank_of(problem: Problem, fit: Fit) -> int:
    """Numerical rank of the fit's scaled Jacobian in the unknowns."""
    return len(problem.free) - null_space(
        scaled(fit.jacobian[:, list(problem.free)], problem.free, problem.length)
    ).shape[1]


def null_space(jacobian: np.ndarray) -> np.ndarray:
    """Orthonormal basis (columns) of the directions the Jacobian does not see."""
    _, singular, vt = np.linalg.svd(jacobian)
    full = np.zeros(vt.shape[0])
    full[: len(singular)] = singular
    top = singular[0] if len(singular) else 0.0
    return vt[full <= RANK_TOL * top].T


def describe_null(null: np.ndarray, free: tuple[int, ...], length: float) -> tuple[str, ...]:
    """Names of the unknowns lying in the null space, then descriptions of its other directions."""
    aligned = [k for k in range(len(free)) if np.linalg.norm(null[k]) > 1.0 - 1e-6]
    labels = [UNKNOWNS[free[k]] for k in aligned]
    projector = null @ null.T
    for k in aligned:
        projector[k, :] = 0.0
        projector[:, k] = 0.0
    values, vectors = np.linalg.eigh(projector)
    for direction in vectors[:, values > 0.5].T:
        full = np.zeros(3)
        full[list(free)] = direction
        if abs(full[2]) < 1e-6:
            labels.append(describe_shift(full[:2]))
        else:
            full = full * np.sign(full[np.argmax(np.abs(full))])
            labels.append(f"the combination ({full[0]:+.3f} dx, {full[1]:+.3f} dy, {full[2]:+.3f} "
                          f"dtheta x {length * 1000:.1f} mm) in the nominal object frame")
    return tuple(labels)


def describe_shift(direction: np.ndarray) -> str:
    """``"dx"``/``"dy"`` for a horizontal direction along an axis, else a description of it."""
    unit = direction / np.linalg.norm(direction)
    for k in (0, 1):
        if abs(unit[k]) > 1.0 - 1e-6:
            return UNKNOWNS[k]
    unit = unit * np.sign(unit[np.argmax(np.abs(unit))])
    return f"the shift along ({unit[0]:+.3f}, {unit[1]:+.3f}) in the nominal object frame"
