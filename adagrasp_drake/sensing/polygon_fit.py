"""The pose-error fit of polygonal bodies (cuboids and prisms): shift and turn of the section.

Each contact lies on a side face (by its measured normal when given, else the nearest face at the
current estimate) and ``(Δx, Δy, Δθ)`` minimise the point-to-face distances
``n_k(Δθ)·(p_i - c) - w_k``; assignment and solve alternate until the assignment is stable. As Δθ
may be anything in the symmetry period and the shift is comparable to the object, the starts come
from a coarse grid over the whole pose range (a few distinct lowest-cost poses), and the solve is
Gauss-Newton with minimum-norm steps (see :func:`_gauss_newton`).
"""

from __future__ import annotations

import math
from functools import partial
from typing import Callable, Sequence

import numpy as np

from adagrasp_drake.objects import ObjectModel, Polygon
from adagrasp_drake.objects.pose import MAX_SHIFT
from adagrasp_drake.sensing.pose_fit import (
    RANK_TOL,
    Fit,
    Problem,
    check_not_collinear,
    pose_jacobian,
    select,
)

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
_MAX_ASSIGNMENTS = 20
"""Most assign/solve rounds from one start."""
_GN_ITERATIONS = 50
"""Most Gauss-Newton steps of one solve."""
_GN_HALVINGS = 30
"""Most halvings of a Gauss-Newton step that does not lower the cost."""
_GN_STEP_TOL = 1e-14
"""Gauss-Newton stops when no scaled unknown moves more than this (m)."""


def fit_polygon(problem: Problem, indices: Sequence[int]) -> Fit:
    """Fit a cuboid or prism to the contacts ``indices``: a coarse grid search over the pose gives
    a few distinct starts, each refined by alternating face assignment and least squares."""
    obj = problem.obj
    index = list(indices)
    points = problem.points[index]
    check_not_collinear(points, rotating=False)
    section = obj.cross_section(0.5 * obj.height)
    fits = [
        _converge(obj, section, points, problem.normals[index], problem.has_normal[index],
                  problem.free, problem.length, start)
        for start in _grid_starts(section, points[:, :2], problem.free, obj.symmetry_period)
    ]
    return select(problem, fits)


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
              start: np.ndarray) -> Fit:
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
    return Fit(q, planar_residuals(obj, points, q), jacobian, tuple(int(k) for k in faces))


def _face_model(section: Polygon, points_xy: np.ndarray, faces: np.ndarray, q: np.ndarray):
    """Point-to-face distances ``n_k(θ)·(p_i - c) - w_k`` (m) and their Jacobian w.r.t. ``q``."""
    normals = section.normals[faces] @ _rot2(q[2]).T
    arm = points_xy - q[:2]
    residuals = np.sum(normals * arm, axis=1) - section.offsets[faces]
    return residuals, pose_jacobian(arm, normals)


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


def planar_residuals(obj: ObjectModel, points: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Exact signed distance (m) of points (in N) from the side surface of a cuboid or prism at the
    pose ``q``: the cross-section's signed distance, evaluated at mid-height."""
    local = (points[:, :2] - q[:2]) @ _rot2(-q[2]).T
    return obj.signed_distance(np.column_stack([local, np.full(len(points), 0.5 * obj.height)]))


def _rot2(theta: float) -> np.ndarray:
    """The 2-D rotation matrix by ``theta`` (rad)."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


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
        step = np.linalg.lstsq(jacobian[:, index] * scale, -residuals, rcond=RANK_TOL)[0]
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
