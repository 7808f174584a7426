"""The pose-error fit of rotating bodies (sphere, cylinder, frustum/cone): where the axis is.

The axis is vertical at the unknown ``c = (Δx, Δy)`` in the nominal object frame; each contact's
distance from the axis is the model's radius at its height. The circle equations
``|p_i,xy - c|^2 = r_i^2``, subtracted pairwise, give a linear system for ``c`` (the paper's closed
form); scipy's least squares then refines it on the object's exact signed distance (for a sphere
the 3-D distance, not only the circle at the contact's height). The mirror image of the result
across the contacts' line is refined too, to tell ambiguous contacts. With only two contacts and
their measured normals, each normal points from the axis to its contact.
"""

from __future__ import annotations

import math
from functools import partial
from typing import Callable, Sequence

import numpy as np
from scipy.optimize import least_squares

from adagrasp_drake.objects import ObjectModel
from adagrasp_drake.sensing.pose_fit import (
    Fit,
    Problem,
    Refusal,
    check_not_collinear,
    pose_jacobian,
    select,
)

NORMAL_TOLERANCE = math.radians(10.0)
"""Error of a measured contact normal accepted when two contacts place a rotating body's axis."""

MIRROR_NORMAL_ANGLE = math.radians(30.0)
"""A rotating-body fit whose surface normal at a contact differs from the measured one by more
than this is not the contacts' pose (it is the mirror image of the right one)."""

_SOLVER_TOL = {"xtol": 1e-15, "ftol": 1e-15, "gtol": 1e-15}
"""Tolerances of scipy's least squares."""


def fit_rotating(problem: Problem, indices: Sequence[int]) -> Fit:
    """Fit the axis of a rotating body to the contacts ``indices``: closed form, then refinement,
    also from the mirror image of the result across the contacts' line (to detect ambiguity)."""
    obj, points = problem.obj, problem.points[list(indices)]
    check_not_collinear(points, rotating=True)
    start = _circle_centre(obj, points)
    fit = _refine(obj, points, start)
    xy = points[:, :2]
    mean = xy.mean(axis=0)
    along = np.linalg.svd(xy - mean)[2][0]
    offset = fit.q[:2] - mean
    mirror = mean + 2.0 * along * (offset @ along) - offset
    fits = [fit, _refine(obj, points, mirror)]
    return select(problem, _agreeing_with_normals(problem, indices, fits))


def _agreeing_with_normals(problem: Problem, indices: Sequence[int], fits: list[Fit]
                           ) -> list[Fit]:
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


def axis_from_normals(obj: ObjectModel, points: np.ndarray, normals: np.ndarray,
                      threshold: float) -> Fit:
    """The axis of a rotating body from too few contacts for the circle fit, with their normals.

    Each contact gives the axis at its point moved inwards by the section radius along the
    horizontal part of its measured normal; the estimate is their mean, refined on the exact
    signed distance from there (which picks the one of the two circle intersections the normals
    point to). Raises :class:`Refusal` when a normal is nearly vertical or the contacts' axes
    disagree by more than ``threshold`` (m) plus what a :data:`NORMAL_TOLERANCE` error of the
    normals explains."""
    horizontal = normals[:, :2]
    size = np.linalg.norm(horizontal, axis=1)
    if np.any(size < 0.2):
        raise Refusal("a contact normal is nearly vertical: it does not show where the axis is")
    radii = np.array([obj.cross_section(min(max(z, 0.0), obj.height)).radius
                      for z in points[:, 2]])
    axes = points[:, :2] - radii[:, None] * horizontal / size[:, None]
    spread = float(np.max(np.linalg.norm(axes - axes.mean(axis=0), axis=1)))
    allowed = threshold + float(np.max(radii)) * math.tan(NORMAL_TOLERANCE)
    if 2.0 * spread > allowed:
        raise Refusal(f"the contacts' normals put the axis {2 * spread * 1000:.1f} mm apart, "
                      f"more than the {allowed * 1000:.1f} mm the outlier threshold and a "
                      f"{math.degrees(NORMAL_TOLERANCE):g} deg normal error allow")
    centre = axes.mean(axis=0)
    fit = _refine(obj, points, centre)
    if np.linalg.norm(fit.q[:2] - centre) > allowed:
        fit = Fit(np.array([centre[0], centre[1], 0.0]),
                  rotating_model(obj, points, np.array([centre[0], centre[1], 0.0]))[0],
                  np.zeros((len(points), 3)), None)
    return fit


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


def rotating_model(obj: ObjectModel, points: np.ndarray, q: np.ndarray):
    """Exact signed distances (m) of ``points`` (in N) to the body with its axis at ``q[:2]``, and
    their Jacobian with respect to (dx, dy, dtheta)."""
    local = points - np.array([q[0], q[1], 0.0])
    _, normals = obj.closest_surface_point(local)
    return obj.signed_distance(local), pose_jacobian(local[:, :2], normals[:, :2])


def _refine(obj: ObjectModel, points: np.ndarray, centre: np.ndarray) -> Fit:
    """Least-squares refinement of the axis position on the exact signed distance."""
    model = partial(rotating_model, obj, points)
    q = _least_squares(model, np.array([centre[0], centre[1], 0.0]), (0, 1))
    residuals, jacobian = model(q)
    return Fit(q, residuals, jacobian, None)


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
