"""Pose-error estimation from fingertip contact points (our reconstruction of the paper's method).

The fingertips touch the object at points ``p_i`` (world frame, m; optionally with the measured
outward surface normal). The object is known; its pose is the nominal one corrected by the project's
pose error (:mod:`adagrasp_drake.objects.pose`): ``X_WO = X_WO_nominal · [Rz(Δθ) | (Δx, Δy, 0)]``. All work
happens in the nominal object frame N, where the error is a planar rigid motion and a contact's
height is known exactly; every residual is a contact's signed distance from the model surface.

- Rotating bodies (sphere, cylinder, frustum/cone): the axis is vertical at the unknown
  ``c = (Δx, Δy)``; each contact's distance from the axis is the model's radius at its height. The
  circle equations ``|p_i,xy - c|^2 = r_i^2``, subtracted pairwise, give a linear system for ``c``
  (the paper's closed form); scipy's least squares then refines it on the object's exact signed
  distance (for a sphere the 3-D distance, not only the circle at the contact's height).
- Cuboids and prisms: each contact lies on a side face (by its measured normal when given, else the
  nearest face at the current estimate) and ``(Δx, Δy, Δθ)`` minimise the point-to-face distances
  ``n_k(Δθ)·(p_i - c) - w_k``; assignment and solve alternate until the assignment is stable. As
  Δθ may be anything in the symmetry period and the shift is comparable to the object, the starts
  come from a coarse grid over the whole pose range (a few distinct lowest-cost poses), and the
  solve is Gauss-Newton with minimum-norm steps (see :func:`_gauss_newton`). Contacts on a flat top
  face carry no planar information and are ignored with a note.

Malformed input raises ValueError naming the field; input that is well-formed but cannot determine
the pose gives an estimate with ``valid=False``, zeros and the reason. After every fit the Jacobian
of the residuals with respect to the unknowns is checked: a (near-)zero singular value is an
undetermined direction, reported by name (``"dx"``, ``"dy"``, ``"dtheta"``) or as a direction.
Distinct poses that fit the contacts about equally well (within a few noise variances of cost) make
the contacts ambiguous: refused rather than guessed. A contact farther than ``outlier_threshold``
from the fitted surface is rejected (leave-one-out: the contact whose removal leaves a clearly best
fit of the rest goes, then the fit is repeated) as long as more than :data:`MIN_CONTACTS` remain;
an outlier that cannot be identified makes the estimate invalid. An outlier is only seen when it
stands out after the fit: with little redundancy (three contacts on a sphere) it spreads over the
others and must be about three times the threshold to be caught; with as many contacts as unknowns
it cannot be seen at all.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import partial
from typing import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import least_squares

from adagrasp_drake.objects import ObjectModel, Polygon
from adagrasp_drake.objects.pose import MAX_SHIFT, PoseError

DEFAULT_OUTLIER_THRESHOLD = 3e-3
"""Largest distance (m) of an accepted contact from the fitted surface: about 3-4 times the contact
noise one expects (the paper's hardware reached about 3 mm), far below a wrong-face error."""

MIN_CONTACTS = 3
"""Fewest side-surface contacts an estimate is made from (the paper's closed form needs three)."""
MIN_CONTACTS_WITH_NORMALS = 2
"""Fewest side contacts of a rotating body when every contact has a measured normal: each gives
the axis directly (the point moved inwards by the section radius along the normal)."""

NORMAL_TOLERANCE = math.radians(10.0)
"""Error of a measured contact normal accepted when two contacts place a rotating body's axis."""

MIRROR_NORMAL_ANGLE = math.radians(30.0)
"""A rotating-body fit whose surface normal at a contact differs from the measured one by more
than this is not the contacts' pose (it is the mirror image of the right one)."""

CAP_BAND = 1e-3
"""A contact without a normal closer than this (m) to the height of a flat top or bottom face is
taken to be on that face; a pose error never changes those heights, and they carry no planar
information."""

COMPONENTS = ("all", "angle", "position")
"""``components`` of :func:`estimate_pose_error`: everything; the paper's first stage (Δθ, and Δx,
Δy where determined); its second stage (Δx, Δy with Δθ known to be 0)."""

_NAMES = ("dx", "dy", "dtheta")
_NORMAL_TOL = 1e-6
"""Allowed deviation of a measured normal's length from 1."""
_CAP_NORMAL_Z = math.cos(math.radians(45.0))
"""A measured normal with a larger |z| component marks a contact on a flat top or bottom face."""
_COLLINEAR_SPREAD = 1e-7
"""Contacts whose horizontal positions lie within this RMS distance (m) of a line are collinear."""
_RANK_TOL = 1e-6
"""Singular values of the (length-scaled) Jacobian below this fraction of the largest are zero."""
_GRID_REACH = MAX_SHIFT + 0.010
"""Largest shift (m) of the coarse pose grid of a cuboid or prism."""
_GRID_SHIFT = 0.004
"""Shift step (m) of the coarse pose grid."""
_GRID_TURN = math.radians(4.0)
"""Angle step (rad) of the coarse pose grid."""
_STARTS = 6
"""Distinct grid poses refined by assignment and least squares."""
_GRID_CANDIDATES = 4000
"""Lowest-scoring grid poses among which the distinct starts are picked."""
_AMBIGUITY_MARGIN = 4.0
"""A fit whose cost (sum of squared residuals) exceeds the best one's by less than this many noise
variances explains the contacts as well: a likelihood ratio below e² under Gaussian noise."""
_NOISE_FLOOR_FRACTION = 0.1
"""Smallest contact noise std assumed when comparing fits, as a fraction of the outlier threshold
(which should be 3-4 noise stds): a residual estimate from few contacts is unreliable, and exact
contacts would make any tiny difference decisive."""
_MAX_ASSIGNMENTS = 20
"""Most assign/solve rounds from one start."""
_SOLVER_TOL = {"xtol": 1e-15, "ftol": 1e-15, "gtol": 1e-15}
"""Tolerances of scipy's least squares (rotating bodies)."""
_GN_ITERATIONS = 50
"""Most Gauss-Newton steps of one solve."""
_GN_HALVINGS = 30
"""Most halvings of a Gauss-Newton step that does not lower the cost."""
_GN_STEP_TOL = 1e-14
"""Gauss-Newton stops when no scaled unknown moves more than this (m)."""


@dataclass(frozen=True, eq=False)
class Contact:
    """One fingertip contact: ``point`` (world, m, 3-vector), the optional ``normal`` (world unit
    outward normal of the object's surface there, pointing from the object towards the finger) and
    the optional ``finger`` name. Arrays are stored read-only; raises ValueError naming the field
    for a point or normal that is not a finite 3-vector, a normal off unit length by more than 1e-6,
    or a finger that is not a string."""

    point: np.ndarray
    normal: np.ndarray | None = None
    finger: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "point", _vector("Contact.point", self.point, "m"))
        if self.normal is not None:
            normal = _vector("Contact.normal", self.normal, "unit")
            length = float(np.linalg.norm(normal))
            if abs(length - 1.0) > _NORMAL_TOL:
                raise ValueError(f"Contact.normal must have unit length (within {_NORMAL_TOL:g}), "
                                 f"got |n| = {length!r}")
            object.__setattr__(self, "normal", normal)
        if self.finger is not None and not isinstance(self.finger, str):
            raise ValueError(f"Contact.finger must be a string or None, got {self.finger!r}")


@dataclass(frozen=True)
class PoseErrorEstimate:
    """The estimated pose error and how it was obtained.

    ``dx, dy`` (m) and ``dtheta`` (rad, in the symmetry period's half range, 0 for rotating bodies)
    follow :mod:`adagrasp_drake.objects.pose`. ``residual_rms`` (m) is the RMS signed distance of the used
    contacts from the fitted surface. ``contacts_used``, ``rejected`` (outliers) and ``ignored``
    (contacts on a flat top or bottom face) index the input contacts. ``valid`` is False with a
    ``reason`` when the contacts cannot give the requested components; then every number is 0.
    ``undetermined`` names components (``"dx"``, ``"dy"``, ``"dtheta"``) or directions the contacts
    cannot see; an undetermined component is reported as 0. ``notes`` explain rejections, ignored
    contacts and the like.
    """

    dx: float
    dy: float
    dtheta: float
    residual_rms: float
    contacts_used: tuple[int, ...]
    rejected: tuple[int, ...]
    valid: bool
    reason: str
    undetermined: tuple[str, ...] = ()
    ignored: tuple[int, ...] = ()
    notes: tuple[str, ...] = ()

    def as_pose_error(self) -> PoseError:
        """The estimate as the project's :class:`~adagrasp_drake.objects.pose.PoseError` (m, rad)."""
        return PoseError(self.dx, self.dy, self.dtheta)


class _Refusal(Exception):
    """Raised inside the fit when the contacts cannot determine the pose; carries the reason."""

    def __init__(self, reason: str, undetermined: tuple[str, ...] = ()) -> None:
        super().__init__(reason)
        self.reason = reason
        self.undetermined = undetermined


@dataclass(frozen=True, eq=False)
class _Problem:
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
class _Fit:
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


def estimate_pose_error(
    obj: ObjectModel,
    X_WO_nominal,
    contacts: Sequence[Contact | ArrayLike],
    *,
    components: str = "all",
    outlier_threshold: float = DEFAULT_OUTLIER_THRESHOLD,
) -> PoseErrorEstimate:
    """Estimate the pose error of ``obj`` from fingertip ``contacts`` on its surface.

    ``X_WO_nominal`` is the nominal object pose (a pydrake RigidTransform); ``contacts`` are
    :class:`Contact` objects or plain world points (m). ``components`` is one of
    :data:`COMPONENTS`: ``"all"``; ``"angle"``, valid when Δθ is determined (Δx, Δy reported where
    determined); ``"position"``, Δθ taken as 0. Rotating bodies have no Δθ and treat all three
    alike. ``outlier_threshold`` (m) is the largest accepted distance of a contact from the fitted
    surface. Raises ValueError naming the field for malformed input; returns ``valid=False`` with
    the reason for fewer than :data:`MIN_CONTACTS` side contacts, collinear contacts, contacts on
    one face, parallel normals, ambiguous fits and outliers that cannot be rejected.
    """
    if components not in COMPONENTS:
        raise ValueError(f"components must be one of {', '.join(COMPONENTS)}, got {components!r}")
    threshold = _positive("outlier_threshold", outlier_threshold, "m")
    points_W, normals_W, has_normal = _parse_contacts(contacts)
    R_NW, p_NW = _inverse_pose("X_WO_nominal", X_WO_nominal)
    needed = (MIN_CONTACTS_WITH_NORMALS if obj.rotating and len(points_W) and has_normal.all()
              else MIN_CONTACTS)
    if len(points_W) < needed:
        return _refused(f"needs at least {needed} contacts, got {len(points_W)}")
    points = points_W @ R_NW.T + p_NW
    normals = normals_W @ R_NW.T
    on_cap = _on_cap(obj, points, normals, has_normal)
    ignored = tuple(int(i) for i in np.flatnonzero(on_cap))
    side = tuple(int(i) for i in np.flatnonzero(~on_cap))
    notes = []
    if ignored:
        listed = ", ".join(str(i) for i in ignored)
        notes.append(f"contacts {listed} are on a flat top or bottom face, which carries no "
                     "planar information: ignored")
    if len(side) < needed:
        return _refused(f"needs at least {needed} contacts on the side surface, got "
                        f"{len(side)}", ignored=ignored, notes=notes)
    if obj.rotating and len(side) < MIN_CONTACTS:
        return _axis_from_normals(obj, points[list(side)], normals[list(side)], side, ignored,
                                  notes, threshold)
    free = (0, 1) if obj.rotating or components == "position" else (0, 1, 2)
    problem = _Problem(obj, points, normals, has_normal, free, threshold, _length_scale(obj))
    fit_subset = partial(_fit_rotating if obj.rotating else _fit_polygon, problem)
    try:
        fit, used, rejected = _fit_robust(problem, fit_subset, side, notes)
    except _Refusal as refusal:
        return _refused(refusal.reason, used=side, ignored=ignored, notes=notes,
                        undetermined=refusal.undetermined)
    return _conclude(problem, fit, used, rejected, ignored, notes, components)


def cramer_rao_bound(
    obj: ObjectModel, X_WO_true, points_world: ArrayLike, sigma: float, *, components: str = "all"
) -> np.ndarray:
    """Cramér-Rao lower bound on the covariance of (Δx, Δy[, Δθ]) (m², m·rad, rad²).

    ``points_world`` (N x 3, m) are contacts on the true surface of ``obj`` at ``X_WO_true`` (a
    pydrake RigidTransform), each with isotropic Gaussian noise of std ``sigma`` (m). Only the noise
    along the surface normal is informative, so the Fisher information is ``Σ J_iᵀ J_i / σ²`` with
    ``J_i`` the gradient of the signed distance with respect to the unknowns; Δθ is among them for
    cuboids and prisms unless ``components="position"``. The shift is expressed in the true object
    frame's axes (they differ from the nominal axes by Δθ, which changes neither the trace nor the
    Δθ variance). Returns the 2x2 or 3x3 inverse Fisher matrix. Raises ValueError naming the field
    for malformed input, or when the points cannot determine the unknowns (singular information).
    """
    if components not in COMPONENTS:
        raise ValueError(f"components must be one of {', '.join(COMPONENTS)}, got {components!r}")
    sigma = _positive("sigma", sigma, "m")
    points_W = _points_array("points_world", points_world)
    R_OW, p_OW = _inverse_pose("X_WO_true", X_WO_true)
    points_O = points_W @ R_OW.T + p_OW
    _, normals_O = obj.closest_surface_point(points_O)
    free = (0, 1) if obj.rotating or components == "position" else (0, 1, 2)
    jacobian = _pose_jacobian(points_O[:, :2], normals_O[:, :2])[:, free]
    null = _null_space(_scaled(jacobian, free, _length_scale(obj)))
    if null.shape[1]:
        labels = ", ".join(_describe_null(null, free, _length_scale(obj)))
        raise ValueError(
            f"points_world cannot determine {labels}: the Fisher information is singular"
        )
    return np.linalg.inv(jacobian.T @ jacobian / sigma**2)


def position_rms_bound(
    obj: ObjectModel, X_WO_true, points_world: ArrayLike, sigma: float, *, components: str = "all"
) -> float:
    """Lower bound (m) on the RMS position error ``sqrt(E[ex² + ey²])``: the square root of the
    trace of the position block of :func:`cramer_rao_bound` (same arguments and errors)."""
    covariance = cramer_rao_bound(obj, X_WO_true, points_world, sigma, components=components)
    return math.sqrt(float(np.trace(covariance[:2, :2])))


# --- input ---------------------------------------------------------------------------------------


def _vector(field: str, value, unit: str) -> np.ndarray:
    """``value`` as a read-only finite float 3-vector, else ValueError naming ``field``."""
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{field} must be a finite 3-vector ({unit}), got {value!r}") from None
    if array.shape != (3,) or not np.all(np.isfinite(array)):
        raise ValueError(f"{field} must be a finite 3-vector ({unit}), got {value!r}")
    array.setflags(write=False)
    return array


def _positive(field: str, value, unit: str) -> float:
    """``value`` as a finite float > 0, else ValueError naming ``field``."""
    try:
        number = math.nan if isinstance(value, bool) else float(value)
    except (TypeError, ValueError):
        number = math.nan
    if not (math.isfinite(number) and number > 0.0):
        raise ValueError(f"{field} must be a finite number > 0 {unit}, got {value!r}")
    return number


def _points_array(field: str, value) -> np.ndarray:
    """``value`` as a finite (N, 3) float array with N >= 1, else ValueError naming ``field``."""
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{field} must be a finite (N, 3) array (m), got {value!r}") from None
    if array.ndim != 2 or array.shape[1] != 3 or len(array) == 0 or not np.all(np.isfinite(array)):
        raise ValueError(f"{field} must be a finite (N, 3) array (m), got shape {array.shape}")
    return array


def _parse_contacts(contacts) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World points (n, 3), normals (n, 3; zero rows where none) and the has-normal mask (n,)."""
    try:
        items = list(contacts)
    except TypeError:
        raise ValueError(
            f"contacts must be a sequence of Contact or 3-vectors, got {contacts!r}"
        ) from None
    points, normals, has_normal = [], [], []
    for i, item in enumerate(items):
        if isinstance(item, Contact):
            contact = item
        else:
            contact = Contact(_vector(f"contacts[{i}]", item, "m"))
        points.append(contact.point)
        normals.append(np.zeros(3) if contact.normal is None else contact.normal)
        has_normal.append(contact.normal is not None)
    return (np.reshape(points, (-1, 3)), np.reshape(normals, (-1, 3)),
            np.array(has_normal, dtype=bool))


def _inverse_pose(field: str, X) -> tuple[np.ndarray, np.ndarray]:
    """Rotation and translation of the inverse of the rigid transform ``X`` (duck-typed)."""
    try:
        matrix = np.asarray(X.GetAsMatrix4(), dtype=float)
    except AttributeError:
        raise ValueError(f"{field} must be a pydrake RigidTransform, got {X!r}") from None
    rotation = matrix[:3, :3]
    return rotation.T, -rotation.T @ matrix[:3, 3]


def _on_cap(obj: ObjectModel, points: np.ndarray, normals: np.ndarray,
            has_normal: np.ndarray) -> np.ndarray:
    """Which contacts (in N) lie on a flat top or bottom face: by the measured normal when there is
    one, else by a height within :data:`CAP_BAND` of such a face."""
    heights = [z for z in (0.0, obj.height) if _has_flat_face(obj, z)]
    near = np.zeros(len(points), dtype=bool)
    for z in heights:
        near |= np.abs(points[:, 2] - z) < CAP_BAND
    by_normal = np.abs(normals[:, 2]) > _CAP_NORMAL_Z
    return np.where(has_normal, by_normal & bool(heights), near)


def _has_flat_face(obj: ObjectModel, z: float) -> bool:
    """True if ``obj`` has a flat face at height ``z`` (0 or its height)."""
    section = obj.cross_section(z)
    return isinstance(section, Polygon) or section.radius > 0.0


def _length_scale(obj: ObjectModel) -> float:
    """The circumradius (m) of a polygonal section; 1 for rotating bodies (which have no angle)."""
    section = obj.cross_section(0.5 * obj.height)
    if isinstance(section, Polygon):
        return float(np.max(np.linalg.norm(section.vertices, axis=1)))
    return 1.0


# --- geometry shared by both fits -----------------------------------------------------------------


def _rot2(theta: float) -> np.ndarray:
    """The 2-D rotation matrix by ``theta`` (rad)."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def _pose_jacobian(arm_xy: np.ndarray, normal_xy: np.ndarray) -> np.ndarray:
    """(n, 3) derivative of the signed distance of points with respect to (dx, dy, dtheta).

    ``arm_xy`` is each point relative to the object's origin and ``normal_xy`` the horizontal part
    of the outward normal there, both in the same axes: moving the object by ``d`` changes the
    distance by ``-n·d``, turning it by ``dθ`` about its origin by ``-(arm × n)_z dθ``.
    """
    moment = arm_xy[:, 0] * normal_xy[:, 1] - arm_xy[:, 1] * normal_xy[:, 0]
    return -np.column_stack([normal_xy, moment])


def _least_squares(model: Callable, q0: np.ndarray, free: tuple[int, ...]) -> np.ndarray:
    """Minimise the residuals of ``model(q) -> (residuals, jacobian (n, 3))`` over ``q[free]`` with
    scipy's Levenberg-Marquardt at tolerances of 1e-15 (for full-rank problems)."""
    index = list(free)

    def full(x: np.ndarray) -> np.ndarray:
        q = q0.copy()
        q[index] = x
        return q

    solution = least_squares(
        lambda x: model(full(x))[0], q0[index], jac=lambda x: model(full(x))[1][:, index],
        method="lm", **_SOLVER_TOL,
    )
    return full(solution.x)


def _gauss_newton(model: Callable, q0: np.ndarray, free: tuple[int, ...],
                  length: float) -> np.ndarray:
    """Minimise the residuals of ``model(q) -> (residuals, jacobian (n, 3))`` over ``q[free]`` by
    Gauss-Newton with minimum-norm steps in the length-scaled unknowns and step halving.

    Minimum-norm steps leave an undetermined direction (contacts on parallel faces only) where it
    started instead of drifting along the infinite face lines, which Levenberg-Marquardt's scaled
    steps do; on determined problems it converges to machine precision in a few steps.
    """
    index = list(free)
    scale = np.array([1.0, 1.0, 1.0 / length])[index]
    q = q0.copy()
    residuals, jacobian = model(q)
    cost = float(residuals @ residuals)
    for _ in range(_GN_ITERATIONS):
        step = np.linalg.lstsq(jacobian[:, index] * scale, -residuals, rcond=_RANK_TOL)[0]
        for _ in range(_GN_HALVINGS):
            trial = q.copy()
            trial[index] += step * scale
            trial_residuals, trial_jacobian = model(trial)
            trial_cost = float(trial_residuals @ trial_residuals)
            if trial_cost <= cost:
                break
            step = 0.5 * step
        else:
            break
        q, residuals, jacobian, cost = trial, trial_residuals, trial_jacobian, trial_cost
        if np.max(np.abs(step)) < _GN_STEP_TOL:
            break
    return q


def _check_not_collinear(points: np.ndarray, rotating: bool) -> None:
    """Refuse contacts whose horizontal positions lie on one line."""
    xy = points[:, :2] - points[:, :2].mean(axis=0)
    singular = np.linalg.svd(xy, compute_uv=False)
    if singular[-1] / math.sqrt(len(points)) >= _COLLINEAR_SPREAD:
        return
    if rotating:
        raise _Refusal("the contacts are collinear in the horizontal plane: the circle centre is "
                       "undetermined (two mirror-image centres fit)", ("dx", "dy"))
    direction = np.linalg.svd(xy)[2][0]
    raise _Refusal("the contacts are collinear in the horizontal plane, as when all are on one "
                   "face: neither the face nor the shift along it can be determined",
                   (_describe_shift(direction),))


def _distinct(a: _Fit, b: _Fit, problem: _Problem) -> bool:
    """True if two fits differ by more than the outlier threshold (angles scaled by the length)."""
    period = problem.obj.symmetry_period
    turn = 0.0 if period is None else _wrap(a.q[2] - b.q[2], period)
    return bool(np.linalg.norm(a.q[:2] - b.q[:2]) > problem.threshold
                or abs(turn) * problem.length > problem.threshold)


def _wrap(theta: float, period: float) -> float:
    """``theta`` (rad) moved by whole periods into [-period/2, period/2]."""
    return float(theta - period * round(theta / period))


def _select(problem: _Problem, fits: list[_Fit]) -> _Fit:
    """The best of several fits; refuses when distinct, determined fits explain the contacts alike.

    Only when the least-cost fit has every residual within the outlier threshold (else it goes on
    to outlier rejection) are the others compared with it: a fit whose cost is within
    :data:`_AMBIGUITY_MARGIN` noise variances (:func:`_noise_variance`) of the best explains the
    contacts as well. If one of those is rank-deficient, the contacts admit a continuum of poses
    and that fit is returned (the caller reports the undetermined direction); if one is a distinct
    pose, the contacts are ambiguous.
    """
    best = min(fits, key=lambda f: f.cost)
    if np.max(np.abs(best.residuals)) > problem.threshold:
        return best
    margin = _AMBIGUITY_MARGIN * _noise_variance(problem, best)
    alike = [f for f in fits if f.cost <= best.cost + margin]
    deficient = [f for f in alike if _rank(problem, f) < len(problem.free)]
    if deficient:
        return min(deficient, key=lambda f: f.cost)
    others = [f for f in alike if _distinct(f, best, problem)]
    if others:
        raise _Refusal(f"the contacts are ambiguous: {len(others) + 1} distinct poses fit them "
                       "about equally well")
    return best


# --- rotating bodies -----------------------------------------------------------------------------


def _fit_rotating(problem: _Problem, indices: Sequence[int]) -> _Fit:
    """Fit the axis of a rotating body to the contacts ``indices``: closed form, then refinement,
    also from the mirror image of the result across the contacts' line (to detect ambiguity)."""
    obj, points = problem.obj, problem.points[list(indices)]
    _check_not_collinear(points, rotating=True)
    start = _circle_centre(obj, points)
    fit = _refine_rotating(obj, points, start)
    xy = points[:, :2]
    mean = xy.mean(axis=0)
    along = np.linalg.svd(xy - mean)[2][0]
    offset = fit.q[:2] - mean
    mirror = mean + 2.0 * along * (offset @ along) - offset
    fits = [fit, _refine_rotating(obj, points, mirror)]
    return _select(problem, _agreeing_with_normals(problem, indices, fits))


def _agreeing_with_normals(problem: _Problem, indices: Sequence[int], fits: list[_Fit]
                           ) -> list[_Fit]:
    """The fits of a rotating body whose surface normals at the contacts agree with the measured
    ones (within :data:`MIRROR_NORMAL_ANGLE`), which tells a fit from its mirror image; all of
    them when no contact has a normal or none agrees."""
    used = [i for i in indices if problem.has_normal[i]]
    if not used:
        return fits
    points, measured = problem.points[used], problem.normals[used]
    agreeing = []
    for fit in fits:
        _, model = problem.obj.closest_surface_point(points - np.array([fit.q[0], fit.q[1], 0.0]))
        if np.all(np.sum(model * measured, axis=1) >= math.cos(MIRROR_NORMAL_ANGLE)):
            agreeing.append(fit)
    return agreeing or fits


def _axis_from_normals(obj: ObjectModel, points: np.ndarray, normals: np.ndarray,
                       used: tuple[int, ...], ignored: tuple[int, ...], notes: list[str],
                       threshold: float) -> PoseErrorEstimate:
    """The axis of a rotating body from too few contacts for the circle fit, with their normals.

    Each contact gives the axis at its point moved inwards by the section radius along the
    horizontal part of its measured normal; the estimate is their mean, refined on the exact
    signed distance from there (which picks the one of the two circle intersections the normals
    point to). Refused when a normal is nearly vertical or the contacts' axes disagree by more
    than ``threshold`` (m) plus what a :data:`NORMAL_TOLERANCE` error of the normals explains."""
    horizontal = normals[:, :2]
    size = np.linalg.norm(horizontal, axis=1)
    if np.any(size < 0.2):
        return _refused("a contact normal is nearly vertical: it does not show where the axis is",
                        used=used, ignored=ignored, notes=notes)
    radii = np.array([obj.cross_section(min(max(z, 0.0), obj.height)).radius
                      for z in points[:, 2]])
    axes = points[:, :2] - radii[:, None] * horizontal / size[:, None]
    spread = float(np.max(np.linalg.norm(axes - axes.mean(axis=0), axis=1)))
    allowed = threshold + float(np.max(radii)) * math.tan(NORMAL_TOLERANCE)
    if 2.0 * spread > allowed:
        return _refused(f"the contacts' normals put the axis {2 * spread * 1000:.1f} mm apart, "
                        f"more than the {allowed * 1000:.1f} mm the outlier threshold and a "
                        f"{math.degrees(NORMAL_TOLERANCE):g} deg normal error allow",
                        used=used, ignored=ignored, notes=notes)
    centre = axes.mean(axis=0)
    fit = _refine_rotating(obj, points, centre)
    if np.linalg.norm(fit.q[:2] - centre) > allowed:
        fit = _Fit(np.array([centre[0], centre[1], 0.0]),
                   _rotating_model(obj, points, np.array([centre[0], centre[1], 0.0]))[0],
                   np.zeros((len(points), 3)), None)
    notes = list(notes) + [f"from {len(points)} contacts and their measured normals"]
    return PoseErrorEstimate(
        dx=float(fit.q[0]), dy=float(fit.q[1]), dtheta=0.0,
        residual_rms=float(np.sqrt(np.mean(fit.residuals**2))), contacts_used=tuple(used),
        rejected=(), valid=True, reason="", ignored=ignored, notes=tuple(notes))


def _circle_centre(obj: ObjectModel, points: np.ndarray) -> np.ndarray:
    """The paper's closed form: the centre (m, in N) from the circle equations of all contact pairs.

    ``|p_i - c|^2 = r_i^2`` minus ``|p_j - c|^2 = r_j^2`` is linear in ``c``:
    ``2 (p_j - p_i)·c = |p_j|^2 - |p_i|^2 - r_j^2 + r_i^2`` (horizontal parts), solved by least
    squares.
    """
    xy = points[:, :2]
    radii = np.array([obj.cross_section(min(max(z, 0.0), obj.height)).radius for z in points[:, 2]])
    i, j = np.triu_indices(len(points), k=1)
    lhs = 2.0 * (xy[j] - xy[i])
    rhs = np.sum(xy[j] ** 2, axis=1) - np.sum(xy[i] ** 2, axis=1) - radii[j] ** 2 + radii[i] ** 2
    return np.linalg.lstsq(lhs, rhs, rcond=None)[0]


def _rotating_model(obj: ObjectModel, points: np.ndarray, q: np.ndarray):
    """Exact signed distances (m) of ``points`` (in N) to the body with its axis at ``q[:2]``, and
    their Jacobian with respect to (dx, dy, dtheta)."""
    local = points - np.array([q[0], q[1], 0.0])
    _, normals = obj.closest_surface_point(local)
    return obj.signed_distance(local), _pose_jacobian(local[:, :2], normals[:, :2])


def _refine_rotating(obj: ObjectModel, points: np.ndarray, centre: np.ndarray) -> _Fit:
    """Least-squares refinement of the axis position on the exact signed distance."""
    model = partial(_rotating_model, obj, points)
    q = _least_squares(model, np.array([centre[0], centre[1], 0.0]), (0, 1))
    residuals, jacobian = model(q)
    return _Fit(q, residuals, jacobian, None)


# --- cuboids and prisms --------------------------------------------------------------------------


def _fit_polygon(problem: _Problem, indices: Sequence[int]) -> _Fit:
    """Fit a cuboid or prism to the contacts ``indices``: a coarse grid search over the pose gives
    a few distinct starts, each refined by alternating face assignment and least squares."""
    obj = problem.obj
    index = list(indices)
    points = problem.points[index]
    _check_not_collinear(points, rotating=False)
    section = obj.cross_section(0.5 * obj.height)
    fits = [
        _converge(obj, section, points, problem.normals[index], problem.has_normal[index],
                  problem.free, problem.length, start)
        for start in _grid_starts(section, points[:, :2], problem.free, obj.symmetry_period)
    ]
    return _select(problem, fits)


def _grid_starts(section: Polygon, points_xy: np.ndarray, free: tuple[int, ...],
                 period: float) -> list[np.ndarray]:
    """The :data:`_STARTS` lowest, mutually distinct poses of a grid over the shift (±
    :data:`_GRID_REACH`, step :data:`_GRID_SHIFT`) and the angle (the symmetry period, step
    :data:`_GRID_TURN`; 0 only if the angle is known), scored by the sum of squared polygon
    functions ``max_k (n_k·p - w_k)`` of the contacts (the signed distance inside, a lower bound
    outside)."""
    axis = np.arange(-_GRID_REACH, _GRID_REACH + 0.5 * _GRID_SHIFT, _GRID_SHIFT)
    shifts = np.stack(np.meshgrid(axis, axis, indexing="ij"), axis=-1).reshape(-1, 2)
    turns = np.arange(-0.5 * period, 0.5 * period, _GRID_TURN) if 2 in free else np.zeros(1)
    cos, sin = np.cos(turns)[:, np.newaxis], np.sin(turns)[:, np.newaxis]
    n_x, n_y = section.normals[:, 0], section.normals[:, 1]
    turned = np.stack([cos * n_x - sin * n_y, sin * n_x + cos * n_y], axis=-1)  # (T, K, 2)
    excess = np.max(
        (turned @ points_xy.T)[:, :, np.newaxis, :]
        - (turned @ shifts.T)[:, :, :, np.newaxis]
        - section.offsets[np.newaxis, :, np.newaxis, np.newaxis],
        axis=1,
    )  # (T, G, n): max over the faces of n_k(θ)·(p_i - t) - w_k
    costs = np.sum(excess * excess, axis=-1).ravel()
    lowest = np.argpartition(costs, _GRID_CANDIDATES)[:_GRID_CANDIDATES] if (
        len(costs) > _GRID_CANDIDATES) else np.arange(len(costs))
    rows, columns = np.unravel_index(lowest[np.argsort(costs[lowest])], (len(turns), len(shifts)))
    x, y, turn = shifts[columns, 0], shifts[columns, 1], turns[rows]
    open_ = np.ones(len(x), dtype=bool)
    starts: list[np.ndarray] = []
    while len(starts) < _STARTS and open_.any():
        k = int(np.argmax(open_))
        starts.append(np.array([x[k], y[k], turn[k]]))
        wrapped = turn - turn[k]
        wrapped -= period * np.round(wrapped / period)
        open_ &= ~((np.abs(x - x[k]) <= 2.0 * _GRID_SHIFT) & (np.abs(y - y[k]) <= 2.0 * _GRID_SHIFT)
                   & (np.abs(wrapped) <= 2.0 * _GRID_TURN))
    return starts


def _converge(obj: ObjectModel, section: Polygon, points: np.ndarray, normals: np.ndarray,
              has_normal: np.ndarray, free: tuple[int, ...], length: float,
              start: np.ndarray) -> _Fit:
    """Alternate face assignment and least squares from the pose ``start`` (dx, dy, dtheta)."""
    q = start.copy()
    faces = None
    for _ in range(_MAX_ASSIGNMENTS):
        assigned = _assign_faces(section, points[:, :2], normals[:, :2], has_normal, q)
        if faces is not None and np.array_equal(assigned, faces):
            break
        faces = assigned
        q = _gauss_newton(partial(_face_model, section, points[:, :2], faces), q, free, length)
    _, jacobian = _face_model(section, points[:, :2], faces, q)
    return _Fit(q, _planar_residuals(obj, points, q), jacobian, tuple(int(k) for k in faces))


def _face_model(section: Polygon, points_xy: np.ndarray, faces: np.ndarray, q: np.ndarray):
    """Point-to-face distances ``n_k(θ)·(p_i - c) - w_k`` (m) and their Jacobian w.r.t. ``q``."""
    normals = section.normals[faces] @ _rot2(q[2]).T
    arm = points_xy - q[:2]
    residuals = np.sum(normals * arm, axis=1) - section.offsets[faces]
    return residuals, _pose_jacobian(arm, normals)


def _assign_faces(section: Polygon, points_xy: np.ndarray, normals_xy: np.ndarray,
                  has_normal: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Side face of each contact at the pose ``q``: the best-aligned face for a measured normal,
    else the face whose segment is nearest the point."""
    back = _rot2(-q[2])
    local = (points_xy - q[:2]) @ back.T
    starts = section.vertices
    edges = np.roll(starts, -1, axis=0) - starts
    rel = local[:, np.newaxis, :] - starts[np.newaxis, :, :]
    t = np.clip(np.sum(rel * edges, axis=-1) / np.sum(edges * edges, axis=-1), 0.0, 1.0)
    gaps = rel - t[..., np.newaxis] * edges
    faces = np.argmin(np.sum(gaps * gaps, axis=-1), axis=1)
    by_normal = np.argmax((normals_xy @ back.T) @ section.normals.T, axis=1)
    return np.where(has_normal, by_normal, faces)


def _planar_residuals(obj: ObjectModel, points: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Exact signed distance (m) of points (in N) from the side surface of a cuboid or prism at the
    pose ``q``: the cross-section's signed distance, evaluated at mid-height."""
    local = (points[:, :2] - q[:2]) @ _rot2(-q[2]).T
    return obj.signed_distance(np.column_stack([local, np.full(len(points), 0.5 * obj.height)]))


# --- outliers, determinacy, result ---------------------------------------------------------------


def _fit_robust(
    problem: _Problem, fit_subset: Callable[[Sequence[int]], _Fit], indices: tuple[int, ...],
    notes: list[str],
) -> tuple[_Fit, tuple[int, ...], tuple[int, ...]]:
    """Fit, then while a contact is beyond the threshold reject the one whose removal leaves the
    lowest cost (without losing determinacy) and refit. Appends a note per rejection; raises
    :class:`_Refusal` when an outlier cannot be rejected."""
    active = list(indices)
    fit = fit_subset(active)
    rejected: list[int] = []
    rank = _rank(problem, fit)
    while np.max(np.abs(fit.residuals)) > problem.threshold:
        worst = active[int(np.argmax(np.abs(fit.residuals)))]
        found = None
        if len(active) > MIN_CONTACTS:
            found = _best_removal(problem, fit_subset, active, rank)
        if found is None:
            distance = float(np.max(np.abs(fit.residuals)))
            raise _Refusal(
                f"contact {worst} is {distance * 1000:.2f} mm off the fitted surface, beyond the "
                f"outlier threshold ({problem.threshold * 1000:g} mm), and the {len(active)} "
                "contacts cannot tell which one is wrong"
            )
        removed, fit = found
        active.remove(removed)
        rejected.append(removed)
        distance = _residual_of(problem, fit, removed)
        side = "outside" if distance > 0.0 else "inside"
        notes.append(f"rejected contact {removed}: {abs(distance) * 1000:.2f} mm {side} the fitted "
                     f"surface (threshold {problem.threshold * 1000:g} mm)")
    return fit, tuple(active), tuple(rejected)


def _best_removal(problem: _Problem, fit_subset: Callable, active: list[int],
                  rank: int) -> tuple[int, _Fit] | None:
    """The contact whose removal gives the lowest-cost fit of the rest (of the same rank), or None
    when no removal works or another removal explains the rest about as well (see :func:`_select`),
    so that the wrong contact cannot be told."""
    candidates = []
    for removed in active:
        try:
            fit = fit_subset([k for k in active if k != removed])
        except _Refusal:
            continue
        if _rank(problem, fit) == rank:
            candidates.append((removed, fit))
    if not candidates:
        return None
    removed, best = min(candidates, key=lambda c: c[1].cost)
    margin = _AMBIGUITY_MARGIN * _noise_variance(problem, best)
    if any(fit.cost <= best.cost + margin for k, fit in candidates if k != removed):
        return None
    return removed, best


def _noise_variance(problem: _Problem, fit: _Fit) -> float:
    """The contact noise variance (m²) estimated from a fit's residuals, at least that of
    :data:`_NOISE_FLOOR_FRACTION` times the outlier threshold (and that without redundancy)."""
    redundancy = len(fit.residuals) - len(problem.free)
    estimate = fit.cost / redundancy if redundancy > 0 else 0.0
    return max(estimate, (_NOISE_FLOOR_FRACTION * problem.threshold) ** 2)


def _residual_of(problem: _Problem, fit: _Fit, index: int) -> float:
    """Signed distance (m) of contact ``index`` from the surface of ``fit``."""
    point = problem.points[index : index + 1]
    if problem.obj.rotating:
        return float(_rotating_model(problem.obj, point, fit.q)[0][0])
    return float(_planar_residuals(problem.obj, point, fit.q)[0])


def _scaled(jacobian: np.ndarray, free: tuple[int, ...], length: float) -> np.ndarray:
    """The Jacobian's columns ``free``, the angle's divided by ``length`` (all dimensionless)."""
    scale = np.array([1.0, 1.0, 1.0 / length])[list(free)]
    return jacobian * scale


def _rank(problem: _Problem, fit: _Fit) -> int:
    """Numerical rank of the fit's scaled Jacobian in the unknowns."""
    return len(problem.free) - _null_space(
        _scaled(fit.jacobian[:, list(problem.free)], problem.free, problem.length)
    ).shape[1]


def _null_space(jacobian: np.ndarray) -> np.ndarray:
    """Orthonormal basis (columns) of the directions the Jacobian does not see."""
    _, singular, vt = np.linalg.svd(jacobian)
    full = np.zeros(vt.shape[0])
    full[: len(singular)] = singular
    top = singular[0] if len(singular) else 0.0
    return vt[full <= _RANK_TOL * top].T


def _describe_null(null: np.ndarray, free: tuple[int, ...], length: float) -> tuple[str, ...]:
    """Names of the unknowns lying in the null space, then descriptions of its other directions."""
    aligned = [k for k in range(len(free)) if np.linalg.norm(null[k]) > 1.0 - 1e-6]
    labels = [_NAMES[free[k]] for k in aligned]
    projector = null @ null.T
    for k in aligned:
        projector[k, :] = 0.0
        projector[:, k] = 0.0
    values, vectors = np.linalg.eigh(projector)
    for direction in vectors[:, values > 0.5].T:
        full = np.zeros(3)
        full[list(free)] = direction
        if abs(full[2]) < 1e-6:
            labels.append(_describe_shift(full[:2]))
        else:
            full = full * np.sign(full[np.argmax(np.abs(full))])
            labels.append(f"the combination ({full[0]:+.3f} dx, {full[1]:+.3f} dy, {full[2]:+.3f} "
                          f"dtheta x {length * 1000:.1f} mm) in the nominal object frame")
    return tuple(labels)


def _describe_shift(direction: np.ndarray) -> str:
    """``"dx"``/``"dy"`` for a horizontal direction along an axis, else a description of it."""
    unit = direction / np.linalg.norm(direction)
    for k in (0, 1):
        if abs(unit[k]) > 1.0 - 1e-6:
            return _NAMES[k]
    unit = unit * np.sign(unit[np.argmax(np.abs(unit))])
    return f"the shift along ({unit[0]:+.3f}, {unit[1]:+.3f}) in the nominal object frame"


def _why_undetermined(fit: _Fit, labels: tuple[str, ...]) -> str:
    """The reason for an undetermined fit, naming the geometric cause when it is a common one."""
    what = ", ".join(labels)
    if fit.faces is not None and len(set(fit.faces)) == 1:
        return f"all {len(fit.faces)} contacts are on one face: {what} cannot be determined"
    normals = -fit.jacobian[:, :2]
    normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    if np.all(np.abs(normals[:, 0] * normals[0, 1] - normals[:, 1] * normals[0, 0]) < 1e-9):
        return f"all contact normals are parallel (opposing faces): {what} cannot be determined"
    return f"the contacts cannot determine {what}"


def _conclude(problem: _Problem, fit: _Fit, used: tuple[int, ...], rejected: tuple[int, ...],
              ignored: tuple[int, ...], notes: list[str], components: str) -> PoseErrorEstimate:
    """The estimate from the final fit: determinacy, validity, wrapped angle, zeroed unknowns."""
    free = problem.free
    null = _null_space(_scaled(fit.jacobian[:, list(free)], free, problem.length))
    labels = _describe_null(null, free, problem.length) if null.shape[1] else ()
    unseen = {free[k] for k in range(len(free)) if np.linalg.norm(null[k]) > 1e-6}
    angle_only = components == "angle" and 2 in free
    if (2 in unseen) if angle_only else bool(unseen):
        return _refused(_why_undetermined(fit, labels), used=used, rejected=rejected,
                        ignored=ignored, notes=notes, undetermined=labels)
    values = [float(fit.q[0]), float(fit.q[1]), 0.0]
    if 2 in free:
        values[2] = _wrap(fit.q[2], problem.obj.symmetry_period)
    for k in unseen:
        values[k] = 0.0
    if labels:
        notes.append(f"{', '.join(labels)} undetermined: reported as 0")
    if max(abs(values[0]), abs(values[1])) > MAX_SHIFT:
        notes.append(f"the estimated shift is outside the ±{MAX_SHIFT * 1000:g} mm workspace")
    return PoseErrorEstimate(
        dx=values[0], dy=values[1], dtheta=values[2],
        residual_rms=float(np.sqrt(np.mean(fit.residuals**2))),
        contacts_used=used, rejected=rejected, valid=True, reason="", undetermined=labels,
        ignored=ignored, notes=tuple(notes),
    )


def _refused(reason: str, *, used: tuple[int, ...] = (), rejected: tuple[int, ...] = (),
             ignored: tuple[int, ...] = (), notes: Sequence[str] = (),
             undetermined: tuple[str, ...] = ()) -> PoseErrorEstimate:
    """An invalid estimate: zeros and the reason."""
    return PoseErrorEstimate(
        dx=0.0, dy=0.0, dtheta=0.0, residual_rms=0.0, contacts_used=tuple(used),
        rejected=tuple(rejected), valid=False, reason=reason, undetermined=tuple(undetermined),
        ignored=tuple(ignored), notes=tuple(notes),
    )


def side_surface_points(obj, layout) -> np.ndarray:
    """Points (m, object frame) on ``obj``'s side surface from a contact layout.

    Rotating bodies: ``layout`` rows ``(azimuth_deg, z)``; cuboids and prisms: rows
    ``(face k, s, z)``, the point a fraction ``s`` along side face ``k`` (from vertex k to k+1 of
    the cross-section) at height ``z``. For synthetic contacts in tests and benchmarks.
    """
    if obj.rotating:
        rows = []
        for azimuth_deg, z in layout:
            r, a = obj.cross_section(z).radius, math.radians(azimuth_deg)
            rows.append((r * math.cos(a), r * math.sin(a), z))
        return np.array(rows)
    vertices = obj.cross_section(0.5 * obj.height).vertices
    count = len(vertices)
    return np.array([(*(vertices[k] + s * (vertices[(k + 1) % count] - vertices[k])), z)
                     for k, s, z in layout])
