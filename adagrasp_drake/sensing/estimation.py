"""Pose-error estimation from fingertip contact points (our reconstruction of the paper's method).

The fingertips touch the object at points ``p_i`` (world frame, m; optionally with the measured
outward surface normal). The object is known; its pose is the nominal one corrected by the project's
pose error (:mod:`adagrasp_drake.objects.pose`): ``X_WO = X_WO_nominal · [Rz(Δθ) | (Δx, Δy, 0)]``.
All work happens in the nominal object frame N, where the error is a planar rigid motion and a
contact's height is known exactly; every residual is a contact's signed distance from the model
surface. Contacts on a flat top face carry no planar information and are ignored with a note.

The fit itself is per shape family: rotating bodies in :mod:`~adagrasp_drake.sensing.rotating_fit`
(the paper's closed form, refined), cuboids and prisms in :mod:`~adagrasp_drake.sensing.polygon_fit`
(face assignment and least squares from a coarse pose grid); what both share is in
:mod:`~adagrasp_drake.sensing.pose_fit`, the bound the estimate is measured against in
:mod:`~adagrasp_drake.sensing.cramer_rao`.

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

from adagrasp_drake.objects import ObjectModel, Polygon
from adagrasp_drake.objects.pose import MAX_SHIFT, PoseError
from adagrasp_drake.sensing.input_checks import finite_vector, inverse_pose, positive
from adagrasp_drake.sensing.polygon_fit import fit_polygon, planar_residuals
from adagrasp_drake.sensing.pose_fit import (
    AMBIGUITY_MARGIN,
    Fit,
    Problem,
    UNKNOWNS,
    Refusal,
    describe_null,
    length_scale,
    noise_variance,
    null_space,
    rank_of,
    scaled,
    wrap,
)
from adagrasp_drake.sensing.rotating_fit import axis_from_normals, fit_rotating, rotating_model

DEFAULT_OUTLIER_THRESHOLD = 3e-3
"""Largest distance (m) of an accepted contact from the fitted surface: about 3-4 times the contact
noise one expects (the paper's hardware reached about 3 mm), far below a wrong-face error."""

MIN_CONTACTS = 3
"""Fewest side-surface contacts an estimate is made from (the paper's closed form needs three)."""
MIN_CONTACTS_WITH_NORMALS = 2
"""Fewest side contacts of a rotating body when every contact has a measured normal: each gives
the axis directly (the point moved inwards by the section radius along the normal)."""

CAP_BAND = 1e-3
"""A contact without a normal closer than this (m) to the height of a flat top or bottom face is
taken to be on that face; a pose error never changes those heights, and they carry no planar
information."""

COMPONENTS = ("all", "angle", "position")
"""``components`` of :func:`estimate_pose_error`: everything; the paper's first stage (Δθ, and Δx,
Δy where determined); its second stage (Δx, Δy with Δθ known to be 0). A request to the
estimator system (:mod:`adagrasp_drake.systems.pose_estimator`) codes them by their index here."""

_NORMAL_TOL = 1e-6
"""Allowed deviation of a measured normal's length from 1."""
_CAP_NORMAL_Z = math.cos(math.radians(45.0))
"""A measured normal with a larger |z| component marks a contact on a flat top or bottom face."""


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
        object.__setattr__(self, "point", finite_vector("Contact.point", self.point, "m"))
        if self.normal is not None:
            normal = finite_vector("Contact.normal", self.normal, "unit")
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
    follow :mod:`adagrasp_drake.objects.pose`. ``residual_rms`` (m) is the RMS signed distance of
    the used contacts from the fitted surface. ``contacts_used``, ``rejected`` (outliers) and
    ``ignored`` (contacts on a flat top or bottom face) index the input contacts. ``valid`` is
    False with a ``reason`` when the contacts cannot give the requested components; then every
    number is 0. ``undetermined`` names components (``"dx"``, ``"dy"``, ``"dtheta"``) or directions
    the contacts cannot see; ``unseen`` names every component that any of them touches, and each
    is reported as 0 (a direction along neither axis zeroes both dx and dy). ``notes`` explain
    rejections, ignored contacts and the like. ``search`` (set by the pose estimator system on a
    refused estimate; None otherwise) is the pose error to look from next: the least motion
    agreeing with the contacts and the paths where fingers met nothing
    (:mod:`~adagrasp_drake.sensing.search`).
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
    unseen: tuple[str, ...] = ()
    ignored: tuple[int, ...] = ()
    notes: tuple[str, ...] = ()
    search: PoseError | None = None

    def as_pose_error(self) -> PoseError:
        """The estimate as the project's :class:`~adagrasp_drake.objects.pose.PoseError`
        (m, rad)."""
        return PoseError(self.dx, self.dy, self.dtheta)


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
    threshold = positive("outlier_threshold", outlier_threshold, "m")
    points_W, normals_W, has_normal = _parse_contacts(contacts)
    R_NW, p_NW = inverse_pose("X_WO_nominal", X_WO_nominal)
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
    free = (0, 1) if obj.rotating or components == "position" else (0, 1, 2)
    problem = Problem(obj, points, normals, has_normal, free, threshold, length_scale(obj))
    fit_subset = partial(fit_rotating if obj.rotating else fit_polygon, problem)
    try:
        if obj.rotating and len(side) < MIN_CONTACTS:
            axis = axis_from_normals(obj, points[list(side)], normals[list(side)], threshold)
            return _from_normals(axis, side, ignored, notes)
        fit, used, rejected = _fit_robust(problem, fit_subset, side, notes)
    except Refusal as refusal:
        return _refused(refusal.reason, used=side, ignored=ignored, notes=notes,
                        undetermined=refusal.undetermined)
    return _conclude(problem, fit, used, rejected, ignored, notes, components)


# --- input ---------------------------------------------------------------------------------------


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
            contact = Contact(finite_vector(f"contacts[{i}]", item, "m"))
        points.append(contact.point)
        normals.append(np.zeros(3) if contact.normal is None else contact.normal)
        has_normal.append(contact.normal is not None)
    return (np.reshape(points, (-1, 3)), np.reshape(normals, (-1, 3)),
            np.array(has_normal, dtype=bool))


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


# --- outliers, determinacy, result ---------------------------------------------------------------


def _fit_robust(
    problem: Problem, fit_subset: Callable[[Sequence[int]], Fit], indices: tuple[int, ...],
    notes: list[str],
) -> tuple[Fit, tuple[int, ...], tuple[int, ...]]:
    """Fit, then while a contact is beyond the threshold reject the one whose removal leaves the
    lowest cost (without losing determinacy) and refit. Appends a note per rejection; raises
    :class:`Refusal` when an outlier cannot be rejected."""
    active = list(indices)
    fit = fit_subset(active)
    rejected: list[int] = []
    rank = rank_of(problem, fit)
    while np.max(np.abs(fit.residuals)) > problem.threshold:
        worst = active[int(np.argmax(np.abs(fit.residuals)))]
        found = None
        if len(active) > MIN_CONTACTS:
            found = _best_removal(problem, fit_subset, active, rank)
        if found is None:
            distance = float(np.max(np.abs(fit.residuals)))
            raise Refusal(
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


def _best_removal(problem: Problem, fit_subset: Callable, active: list[int],
                  rank: int) -> tuple[int, Fit] | None:
    """The contact whose removal gives the lowest-cost fit of the rest (of the same rank), or None
    when no removal works or another removal explains the rest about as well (see :func:`select`),
    so that the wrong contact cannot be told."""
    candidates = []
    for removed in active:
        try:
            fit = fit_subset([k for k in active if k != removed])
        except Refusal:
            continue
        if rank_of(problem, fit) == rank:
            candidates.append((removed, fit))
    if not candidates:
        return None
    removed, best = min(candidates, key=lambda c: c[1].cost)
    margin = AMBIGUITY_MARGIN * noise_variance(problem, best)
    if any(fit.cost <= best.cost + margin for k, fit in candidates if k != removed):
        return None
    return removed, best


def _residual_of(problem: Problem, fit: Fit, index: int) -> float:
    """Signed distance (m) of contact ``index`` from the surface of ``fit``."""
    point = problem.points[index : index + 1]
    if problem.obj.rotating:
        return float(rotating_model(problem.obj, point, fit.q)[0][0])
    return float(planar_residuals(problem.obj, point, fit.q)[0])


def _why_undetermined(fit: Fit, labels: tuple[str, ...]) -> str:
    """The reason for an undetermined fit, naming the geometric cause when it is a common one."""
    what = ", ".join(labels)
    if fit.faces is not None and len(set(fit.faces)) == 1:
        return f"all {len(fit.faces)} contacts are on one face: {what} cannot be determined"
    normals = -fit.jacobian[:, :2]
    normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    if np.all(np.abs(normals[:, 0] * normals[0, 1] - normals[:, 1] * normals[0, 0]) < 1e-9):
        return f"all contact normals are parallel (opposing faces): {what} cannot be determined"
    return f"the contacts cannot determine {what}"


def _conclude(problem: Problem, fit: Fit, used: tuple[int, ...], rejected: tuple[int, ...],
              ignored: tuple[int, ...], notes: list[str], components: str) -> PoseErrorEstimate:
    """The estimate from the final fit: determinacy, validity, wrapped angle, zeroed unknowns."""
    free = problem.free
    null = null_space(scaled(fit.jacobian[:, list(free)], free, problem.length))
    labels = describe_null(null, free, problem.length) if null.shape[1] else ()
    unseen = {free[k] for k in range(len(free)) if np.linalg.norm(null[k]) > 1e-6}
    angle_only = components == "angle" and 2 in free
    if (2 in unseen) if angle_only else bool(unseen):
        return _refused(_why_undetermined(fit, labels), used=used, rejected=rejected,
                        ignored=ignored, notes=notes, undetermined=labels)
    values = [float(fit.q[0]), float(fit.q[1]), 0.0]
    if 2 in free:
        values[2] = wrap(fit.q[2], problem.obj.symmetry_period)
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
        unseen=tuple(UNKNOWNS[k] for k in sorted(unseen)), ignored=ignored, notes=tuple(notes),
    )


def _from_normals(fit: Fit, used: tuple[int, ...], ignored: tuple[int, ...],
                  notes: list[str]) -> PoseErrorEstimate:
    """The estimate from a rotating body's axis placed by too few contacts and their normals."""
    notes = list(notes) + [f"from {len(used)} contacts and their measured normals"]
    return PoseErrorEstimate(
        dx=float(fit.q[0]), dy=float(fit.q[1]), dtheta=0.0,
        residual_rms=float(np.sqrt(np.mean(fit.residuals**2))), contacts_used=tuple(used),
        rejected=(), valid=True, reason="", ignored=ignored, notes=tuple(notes))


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
