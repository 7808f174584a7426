"""The Cramér-Rao lower bound of the pose-error estimate: how well noisy contacts can fix the pose.

With isotropic Gaussian contact noise only the part along the surface normal is informative, so a
contact's Fisher information is its signed distance's pose gradient, squared, over the variance.
The bound is what :func:`adagrasp_drake.sensing.estimation.estimate_pose_error` is measured against
(``benchmarks/bench_estimation.py``).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from adagrasp_drake.objects import ObjectModel
from adagrasp_drake.sensing.estimation import COMPONENTS
from adagrasp_drake.sensing.input_checks import inverse_pose, points_array, positive
from adagrasp_drake.sensing.pose_fit import (
    describe_null,
    length_scale,
    null_space,
    pose_jacobian,
    scaled,
)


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
    sigma = positive("sigma", sigma, "m")
    points_W = points_array("points_world", points_world)
    R_OW, p_OW = inverse_pose("X_WO_true", X_WO_true)
    points_O = points_W @ R_OW.T + p_OW
    _, normals_O = obj.closest_surface_point(points_O)
    free = (0, 1) if obj.rotating or components == "position" else (0, 1, 2)
    jacobian = pose_jacobian(points_O[:, :2], normals_O[:, :2])[:, free]
    null = null_space(scaled(jacobian, free, length_scale(obj)))
    if null.shape[1]:
        labels = ", ".join(describe_null(null, free, length_scale(obj)))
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
