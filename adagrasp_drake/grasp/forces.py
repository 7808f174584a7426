"""Grasp force distribution: fingertip normal forces that hold an object against its weight.

Each contact force is a non-negative combination ``f_i = sum_j beta_ij f_ij`` of the linearised
friction-cone edges of :func:`adagrasp_drake.grasp.quality.primitive_wrenches` (the same edges as
the Q-distance). An edge's normal component is 1, so contact ``i`` presses with the normal force
``F_i = sum_j beta_ij``. The forces must balance ``safety_factor`` times the object's weight in all
six wrench components (forces, and torques about the centre of mass, where the weight acts), keep
every ``F_i`` in ``[min_force, max_force]`` and, among those, use the smallest largest normal force;
ties are broken by the smallest total normal force (a second LP), so no finger squeezes more than it
must. Both are linear programs solved with HiGHS. A thumb opposing four fingers balances their
inward push and typically carries the largest normal force; the LP decides how much, no closed form
is assumed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog

from adagrasp_drake.grasp.quality import _as_float_array, _as_scalar, primitive_wrenches
from adagrasp_drake.robot.hand import MAX_FINGERTIP_FORCE

_HIGHS_OPTIONS = {"primal_feasibility_tolerance": 1e-9, "dual_feasibility_tolerance": 1e-9}
_TIE_SLACK = 1e-9
"""Relative slack on the largest normal force while the second LP minimises the total."""


def commanded_grasp_force(force: float, scale: float, minimum: float) -> float:
    """A planned grasp force (N) as the controller commands it: times ``scale``, at least
    ``minimum`` (N), at most the fingertip limit."""
    return float(np.clip(scale * force, minimum, MAX_FINGERTIP_FORCE))


class GraspForceError(ValueError):
    """No normal forces within the limits hold the object: the message says which limit binds."""


@dataclass(frozen=True)
class GraspForces:
    """A force distribution that holds the object: arrays are read-only.

    ``normal_forces`` (N,) and ``max_normal_force`` in N; ``contact_forces`` (N x 3) the force each
    finger applies to the object, world frame, N; ``safety_factor`` the multiple of the weight held.
    """

    normal_forces: np.ndarray
    contact_forces: np.ndarray
    max_normal_force: float
    safety_factor: float


def _scaled_wrenches(points: np.ndarray, normals, mu, center: np.ndarray,
                     n_edges: int) -> np.ndarray:
    """The contacts' cone-edge wrenches with torques in units of force: scaled by the grasp's
    size, so that HiGHS sees rows of similar magnitude."""
    length = float(np.sqrt(np.einsum("ij,ij->i", points - center, points - center).max())) or 1.0
    return primitive_wrenches(points, normals, mu, center=center, torque_scale=1.0 / length,
                              n_edges=n_edges)


def _edge_sums(count: int, edges: int) -> np.ndarray:
    """The (count, count * edges) matrix whose row i sums contact i's edge weights."""
    return np.kron(np.eye(count), np.ones(edges))


def _force_lp(
    wrenches: np.ndarray, count: int, load: np.ndarray, min_force: float, ceiling, total: bool
):
    """HiGHS LP over edge weights and ``t``: balance ``load``, ``min_force <= F_i <= t <= ceiling``.

    Minimises ``t`` (the largest normal force) or, with ``total``, the sum of the normal forces.
    ``ceiling`` None means no upper limit.
    """
    edges = len(wrenches) // count
    sums = _edge_sums(count, edges)
    a_ub = np.block([[sums, -np.ones((count, 1))], [-sums, np.zeros((count, 1))]])
    b_ub = np.concatenate((np.zeros(count), np.full(count, -min_force)))
    a_eq = np.hstack((wrenches.T, np.zeros((6, 1))))
    cost = np.zeros(count * edges + 1)
    if total:
        cost[:-1] = 1.0
    else:
        cost[-1] = 1.0
    bounds = [(0.0, None)] * (count * edges) + [(min_force, ceiling)]
    return linprog(
        cost, A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=load, bounds=bounds, method="highs",
        options=_HIGHS_OPTIONS,
    )


def grasp_forces(
    points,
    normals,
    mu,
    *,
    mass,
    center,
    gravity=(0.0, 0.0, -9.81),
    safety_factor=2.0,
    max_force=10.0,
    min_force=0.5,
    n_edges=8,
) -> GraspForces:
    """Normal forces (N) for each contact that hold ``safety_factor`` times the object's weight.

    ``points`` (N x 3, m) and inward unit ``normals`` (N x 3) are the contacts, ``mu`` their Coulomb
    coefficient (linearised with ``n_edges`` cone edges), ``mass`` (kg) and ``center`` (m) the
    object's mass and centre of mass, ``gravity`` (m/s^2) the gravity vector. The contact forces
    balance ``-safety_factor * mass * gravity`` in force and torque about ``center``, lie in their
    cones, have normal components in ``[min_force, max_force]`` (N) and minimise the largest one
    (see the module docstring). Raises GraspForceError when no such forces exist, saying whether the
    object is too heavy for ``max_force`` (and what the grasp would need) or the contacts cannot
    hold the load at all; ValueError naming the field for bad input (as
    :func:`adagrasp_drake.grasp.quality.primitive_wrenches`, a non-positive or non-finite mass, a
    ``safety_factor`` below 1, ``max_force <= 0`` or ``min_force`` outside ``[0, max_force]``).
    """
    mass = _as_scalar("mass", mass, low=0.0, low_inclusive=False)
    center = _as_float_array("center", center, (3,))
    gravity = _as_float_array("gravity", gravity, (3,))
    safety_factor = _as_scalar("safety_factor", safety_factor, low=1.0, low_inclusive=True)
    max_force = _as_scalar("max_force", max_force, low=0.0, low_inclusive=False)
    min_force = _as_scalar("min_force", min_force, low=0.0, low_inclusive=True)
    if min_force > max_force:
        raise ValueError(
            f"min_force must be in [0, max_force = {max_force!r}] N, got {min_force!r}"
        )
    points = _as_float_array("points", points, (None, 3))
    wrenches = _scaled_wrenches(points, normals, mu, center, n_edges)
    count = len(points)

    load = np.zeros(6)
    load[:3] = -safety_factor * mass * gravity  # what the fingers must supply
    result = _force_lp(wrenches, count, load, min_force, max_force, total=False)
    if result.status == 2:
        _raise_infeasible(wrenches, count, load, mass, safety_factor, max_force, min_force)
    if result.status != 0:
        raise RuntimeError(f"the grasp force LP failed: {result.message}")
    ceiling = min(max_force, float(result.x[-1]) * (1.0 + _TIE_SLACK) + _TIE_SLACK)
    result = _force_lp(wrenches, count, load, min_force, ceiling, total=True)
    if result.status != 0:
        raise RuntimeError(f"the grasp force LP (smallest total) failed: {result.message}")

    beta = result.x[:-1].reshape(count, -1)
    normal_forces = beta.sum(axis=1)
    contact_forces = np.einsum("ij,ijk->ik", beta, wrenches[:, :3].reshape(count, -1, 3))
    normal_forces.flags.writeable = False
    contact_forces.flags.writeable = False
    return GraspForces(
        normal_forces=normal_forces,
        contact_forces=contact_forces,
        max_normal_force=float(normal_forces.max()),
        safety_factor=safety_factor,
    )


def _raise_infeasible(wrenches, count, load, mass, safety_factor, max_force, min_force):
    """Raise GraspForceError saying which limit makes the force LP infeasible."""
    held = f"{safety_factor:g} x the weight of {mass:g} kg"
    unlimited = _force_lp(wrenches, count, load, min_force, None, total=False)
    if unlimited.status == 0:
        raise GraspForceError(
            f"too heavy: holding {held} needs a normal force of {unlimited.x[-1]:.4g} N on some "
            f"contact, above max_force = {max_force:g} N"
        )
    if min_force > 0.0 and _force_lp(wrenches, count, load, 0.0, None, total=False).status == 0:
        raise GraspForceError(
            f"the contacts can hold {held} only with some normal force below min_force = "
            f"{min_force:g} N: they cannot squeeze the object (not force closure)"
        )
    raise GraspForceError(
        f"the contacts cannot balance {held} within their friction cones at any normal forces "
        "(not force closure)"
    )


def weight_held(points, normals, mu, max_forces, *, mass, center,
                gravity=(0.0, 0.0, -9.81), n_edges=8) -> bool:
    """Whether contacts whose normal forces are capped finger by finger hold the object's weight.

    ``max_forces`` (N,) caps each contact's normal force (N): a force-coordination finger presses
    with at most its commanded grasp force. True when contact forces in the friction cones (the
    cone edges of :func:`grasp_forces`), each within its cap, balance the weight ``mass`` (kg) at
    ``center`` (m) in force and torque: one feasibility LP. ``points``, ``normals`` and ``mu`` as
    :func:`grasp_forces`; raises ValueError naming the field for bad input.
    """
    mass = _as_scalar("mass", mass, low=0.0, low_inclusive=False)
    center = _as_float_array("center", center, (3,))
    points = _as_float_array("points", points, (None, 3))
    caps = _as_float_array("max_forces", max_forces, (len(points),))
    if not np.all(caps >= 0.0):
        raise ValueError(f"max_forces must be >= 0 N, got {caps.tolist()!r}")
    wrenches = _scaled_wrenches(points, normals, mu, center, n_edges)
    load = np.zeros(6)
    load[:3] = -mass * _as_float_array("gravity", gravity, (3,))
    result = linprog(np.zeros(len(wrenches)), A_ub=_edge_sums(len(points), n_edges), b_ub=caps,
                     A_eq=wrenches.T, b_eq=load,
                     bounds=[(0.0, None)] * len(wrenches), method="highs",
                     options=_HIGHS_OPTIONS)
    if result.status not in (0, 2):
        raise RuntimeError(f"the held-weight LP failed: {result.message}")
    return result.status == 0
