"""Grasp quality: the signed Q-distance of Zhu & Wang (2003) between the origin and the wrench hull.

A grasp is a set of point contacts with Coulomb friction on a rigid object. Each contact's friction
cone is replaced by ``m`` edges, each edge gives a *primitive wrench* (force and scaled torque about
the object's centre of mass), and ``W`` is the convex hull of all of them in R^6. The signed
Q-distance ``dQ`` is positive outside ``W`` (how far the origin is from ``W`` in the gauge of ``Q``)
and negative inside (minus the largest ``t`` with ``t Q`` inside ``W``), so ``dQ < 0`` means force
closure and more negative is better. ``Q`` is the unit ball (then ``-dQ`` is the Ferrari-Canny
epsilon), the unit cube or the unit cross-polytope. The cone edges, the torque scale and the
degenerate rule follow ``docs/method.md`` section 5 (our reconstruction of the paper's definitions).

How it is computed (:func:`q_distance`):

1. *Inside or outside.* The nearest point ``x*`` of ``W`` to the origin, exactly: the projection of
   ``(0, 1)`` onto the cone spanned by the columns ``(w_k, 1)`` is ``s (x*, 1)`` with
   ``s = 1 / (1 + |x*|^2)``, so one non-negative least-squares solve (``scipy.optimize.nnls``) gives
   ``x*`` without any penalty weight; it is polished by projecting the origin onto the affine hull
   of the active wrenches and accepted only with its optimality certificate ``w_k . x* >= |x*|^2``
   for all ``k``. SciPy's NNLS can stop early on degenerate input (a single contact here,
   scipy/scipy#25389), so when the certificate fails Wolfe's nearest-point method answers. Outside,
   the ball answer is ``|x*|``; the cube and cross-polytope answers come from a HiGHS LP.
2. *Inside.* The active wrenches of that solve form a simplex that contains the origin (extended to
   a full-dimensional one if needed, which also detects an affine rank below 6: then ``dQ = 0``). An
   expanding polytope (EPA) grows it inside ``W``: take the facet with the smallest ``-b / h_Q(a)``,
   ask ``W`` for its support point along the facet normal, and if that point lies beyond the facet,
   replace the facets it sees by the cone from their horizon. Each new facet's hyperplane is the
   member of the pencil through its horizon ridge that passes the new point, a combination of the
   two facets sharing that ridge (no linear solve). The polytope stays inside ``W``, so its Q-depth
   never exceeds ``W``'s; when the chosen facet has no wrench beyond it, it supports ``W`` and the
   depths are equal. The winning facet is recomputed exactly from its six vertices before it is
   accepted. Only the wrenches near the nearest facet ever enter (about 18 of 40 for five contacts),
   so this is several times faster than enumerating every facet with Qhull. If the facet structure
   fails a check (a ridge not shared by exactly two facets, a drifted normal, a flat start), the
   full Qhull enumeration of :func:`q_distance_reference` answers instead.

Distances within ``1e-12`` times the largest wrench norm of zero are returned as exactly 0 (the
boundary: not force closure).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy.optimize import linprog, nnls
from scipy.spatial import ConvexHull

Q_SHAPES = ("ball", "cube", "cross")
"""The unit balls ``Q`` a Q-distance can use: L2 ball, cube (L∞), cross-polytope (L1)."""

_ZERO_TOL = 1e-12
"""Distances below this fraction of the largest wrench norm count as 0 (origin on the boundary)."""

_RANK_TOL = 1e-9
"""A hull thinner than this fraction of the largest wrench norm counts as having affine rank < 6."""

_NORMAL_DRIFT_TOL = 1e-7
"""The largest accepted difference between a facet's propagated and its exactly computed normal."""

_NORMAL_TOL = 1e-6
"""Allowed deviation of an input normal's length from 1."""

# The facets of a 7-vertex simplex: facet j is the simplex without vertex j, so the facet across the
# ridge opposite position i of facet j is the one without vertex _OMIT[j, i].
_OMIT = np.array([[i for i in range(7) if i != j] for j in range(7)])


def _as_float_array(field: str, value, shape: tuple[int | None, ...]) -> np.ndarray:
    """``value`` as a float array of ``shape`` (None: any length > 0), else ValueError naming it."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{field} must be a numeric array of shape {_shape_text(shape)}") from None
    if array.ndim != len(shape) or any(s is not None and s != a
                                       for s, a in zip(shape, array.shape)):
        raise ValueError(f"{field} must have shape {_shape_text(shape)}, got {array.shape}")
    if array.size == 0:
        raise ValueError(f"{field} must not be empty, got shape {array.shape}")
    if not np.isfinite(array).all():
        raise ValueError(f"{field} must be finite, got a NaN or infinity")
    return array


def _shape_text(shape: tuple[int | None, ...]) -> str:
    return str(tuple("N" if s is None else s for s in shape)).replace("'", "")


def _as_scalar(field: str, value, *, low: float, low_inclusive: bool) -> float:
    """``value`` as a finite float ``>= low`` (or ``> low``), else a ValueError naming ``field``."""
    bound = f">= {low:g}" if low_inclusive else f"> {low:g}"
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{field} must be a finite number {bound}, got {value!r}") from None
    if not math.isfinite(number) or number < low or (number == low and not low_inclusive):
        raise ValueError(f"{field} must be a finite number {bound}, got {value!r}")
    return number


def _as_edge_count(n_edges) -> int:
    if isinstance(n_edges, bool) or not isinstance(n_edges, (int, np.integer)) or n_edges < 3:
        raise ValueError(f"n_edges must be an integer >= 3, got {n_edges!r}")
    return int(n_edges)


def _as_q(q) -> str:
    if q not in Q_SHAPES:
        raise ValueError(f"q must be one of {Q_SHAPES}, got {q!r}")
    return q


def _validated_contacts(points, normals, mu, n_edges) -> tuple[np.ndarray, np.ndarray, float, int]:
    """Checked ``points`` (N x 3), unit ``normals`` (N x 3), ``mu`` and ``n_edges``."""
    points = _as_float_array("points", points, (None, 3))
    normals = _as_float_array("normals", normals, (None, 3))
    if len(normals) != len(points):
        raise ValueError(f"normals must have one row per point: {len(normals)} normals, "
                         f"{len(points)} points")
    lengths = np.sqrt(np.einsum("ij,ij->i", normals, normals))
    worst = int(np.argmax(np.abs(lengths - 1.0)))
    if abs(lengths[worst] - 1.0) > _NORMAL_TOL:
        raise ValueError(
            f"normals must be unit vectors (length within {_NORMAL_TOL:g} of 1), "
            f"normals[{worst}] has length {lengths[worst]!r}"
        )
    mu = _as_scalar("mu", mu, low=0.0, low_inclusive=True)
    return points, normals / lengths[:, None], mu, _as_edge_count(n_edges)


@lru_cache(maxsize=16)
def _edge_basis(n_edges: int) -> np.ndarray:
    """Rows ``[1, cos theta_j, sin theta_j]`` with ``theta_j = 2 pi j / n_edges``, n_edges x 3."""
    theta = 2.0 * np.pi * np.arange(n_edges) / n_edges
    basis = np.column_stack((np.ones(n_edges), np.cos(theta), np.sin(theta)))
    basis.flags.writeable = False
    return basis


_NEXT = np.array([1, 2, 0])
_PREVIOUS = np.array([2, 0, 1])


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Cross product along the last axis, broadcasting (``np.cross`` is slower for small arrays)."""
    u_next, u_previous = u.take(_NEXT, axis=-1), u.take(_PREVIOUS, axis=-1)
    return u_next * v.take(_PREVIOUS, axis=-1) - u_previous * v.take(_NEXT, axis=-1)


def _wrenches(points, normals, mu, center, torque_scale, n_edges) -> np.ndarray:
    """The primitive wrenches of checked inputs, (N * n_edges) x 6, contact-major.

    Each contact's wrenches are affine in the edge angle, ``w_ij = G0_i + cos theta_j G1_i +
    sin theta_j G2_i`` with generators ``G = [n ; l r x n]``, ``mu [t1 ; l r x t1]``,
    ``mu [t2 ; l r x t2]``, so all of them come from one product with the edge basis.
    """
    count = len(points)
    helper = np.zeros((count, 3))
    use_y = np.abs(normals[:, 0]) >= 0.9
    helper[:, 0] = ~use_y
    helper[:, 1] = use_y
    t1 = _cross(normals, helper)
    t1 /= np.sqrt(np.einsum("ij,ij->i", t1, t1))[:, None]
    generators = np.empty((3, count, 6))
    frame = generators[:, :, :3]
    frame[0] = normals
    frame[1] = mu * t1
    frame[2] = mu * _cross(normals, t1)
    generators[:, :, 3:] = _cross(torque_scale * (points - center), frame)
    edges = _edge_basis(n_edges) @ generators.reshape(3, -1)  # n_edges x (N * 6)
    return edges.reshape(n_edges, count, 6).transpose(1, 0, 2).reshape(-1, 6)


def primitive_wrenches(points, normals, mu, *, center, torque_scale, n_edges=8) -> np.ndarray:
    """The primitive contact wrenches of a grasp, an (N * n_edges) x 6 array, contact-major.

    ``points`` (N x 3, m) are the contact points, ``normals`` (N x 3) the *inward* unit normals
    (into the object, the direction the finger pushes), ``mu`` the Coulomb coefficient, ``center``
    (m) the object's centre of mass and ``torque_scale`` (1/m) the torque scale ``1/rho``, ``rho``
    the object's largest distance from ``center``. Row ``i * n_edges + j`` is
    ``[f_ij ; torque_scale (p_i - c) x f_ij]`` with the cone edge
    ``f_ij = n_i + mu (cos theta_j t1_i + sin theta_j t2_i)``, ``theta_j = 2 pi j / n_edges``
    (normal component 1, not normalised), ``t1 = normalize(n x a)``, ``a = e_x`` unless
    ``|n_x| >= 0.9``, then ``e_y``, and ``t2 = n x t1``. Normals are renormalised. Raises ValueError
    naming the field for wrong shapes, non-finite values, non-unit normals (tolerance 1e-6),
    ``mu < 0``, ``torque_scale <= 0`` or ``n_edges < 3``.
    """
    points, normals, mu, n_edges = _validated_contacts(points, normals, mu, n_edges)
    center = _as_float_array("center", center, (3,))
    torque_scale = _as_scalar("torque_scale", torque_scale, low=0.0, low_inclusive=False)
    return _wrenches(points, normals, mu, center, torque_scale, n_edges)


def _validated_wrenches(wrenches) -> np.ndarray:
    return _as_float_array("wrenches", wrenches, (None, 6))


def _support(normals: np.ndarray, q: str) -> np.ndarray:
    """The support function h_Q of the unit ``q`` at each row of ``normals`` (unit-length rows)."""
    if q == "ball":
        return np.ones(len(normals))
    if q == "cube":
        return np.abs(normals).sum(axis=1)
    return np.abs(normals).max(axis=1)


def _affine_projection(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The point of aff(``points``) (k x 6) nearest the origin, and its affine weights."""
    if len(points) == 1:
        return points[0].copy(), np.ones(1)
    base = points[0]
    span = (points[1:] - base).T
    coefficients = np.linalg.lstsq(span, -base, rcond=None)[0]
    return base + span @ coefficients, np.concatenate(([1.0 - coefficients.sum()], coefficients))


def _is_nearest(w: np.ndarray, x: np.ndarray, scale: float) -> bool:
    """Whether a point ``x`` of conv(w) is the nearest to the origin, to 1e-12 x scale.

    Optimality certificate: every wrench has ``w_k . x >= |x|^2`` (then the hyperplane through ``x``
    normal to it separates the origin from conv(w)). The distance ``|x|`` exceeds the true one by at
    most ``(|x|^2 - min_k w_k . x) / |x|``, which is what the tolerance bounds.
    """
    length = float(np.sqrt(x @ x))
    return float((w @ x).min()) >= length * (length - _ZERO_TOL * scale)


def _nearest_point_wolfe(w: np.ndarray, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """The point of conv(w) nearest the origin and the wrenches it combines, by Wolfe's method.

    Wolfe (1976), "Finding the nearest point in a polytope": keep a corral of affinely independent
    wrenches whose affine projection of the origin lies inside their hull; add the wrench that most
    violates the optimality certificate, and when the new projection leaves the hull, step back to
    its boundary and drop the wrenches whose weight vanishes. Exact up to rounding (the result is
    the projection onto the final corral's affine hull); used when the NNLS answer fails its check.
    """
    squares = np.einsum("ij,ij->i", w, w)
    corral = [int(squares.argmin())]
    weights = np.ones(1)
    x = w[corral[0]].copy()
    for _ in range(50 * len(w)):
        length = float(np.sqrt(x @ x))
        if length <= 1e-3 * _ZERO_TOL * scale:
            break
        heights = w @ x
        j = int(heights.argmin())
        if length * length - heights[j] <= 1e-3 * _ZERO_TOL * scale * length or j in corral:
            break
        corral.append(j)
        weights = np.append(weights, 0.0)
        while True:
            _, affine = _affine_projection(w[corral])
            if affine.min() > 0.0:
                weights = affine
                break
            if affine[-1] <= 0.0 and weights[-1] == 0.0:
                return x, np.array(corral[:-1])  # the new wrench cannot enter: rounding limit
            # Step from the current weights towards the affine ones up to the first zero weight.
            falling = affine < weights
            step = min(1.0, float((weights[falling] / (weights[falling] - affine[falling])).min()))
            weights = step * affine + (1.0 - step) * weights
            weights[int(weights.argmin())] = 0.0
            keep = weights > 0.0
            corral = [c for c, k in zip(corral, keep) if k]
            weights = weights[keep] / weights[keep].sum()
        x = weights @ w[corral]
    return x, np.array(corral)


def _nearest_point(w: np.ndarray, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """The point of conv(w) nearest the origin and the indices of the wrenches it combines.

    First non-negative least squares on the columns ``(w_k, 1)`` with target ``(0, 1)`` (see the
    module docstring), polished by projecting the origin onto the affine hull of the active
    wrenches; the answer is accepted only with its optimality certificate (:func:`_is_nearest`) or
    when it is within the zero tolerance of the origin (a point of the hull, so the origin is in
    it). SciPy's NNLS can stop at a suboptimal point on degenerate input (scipy/scipy#25389: it does
    here for a single contact), so otherwise Wolfe's method answers.
    """
    k = len(w)
    system = np.empty((7, k))
    system[:6] = w.T
    system[6] = 1.0
    target = np.zeros(7)
    target[6] = 1.0
    try:
        weights, _ = nnls(system, target, maxiter=50 * k)
    except RuntimeError:
        return _nearest_point_wolfe(w, scale)
    active = (weights > 0.0).nonzero()[0]
    if len(active) == 0:
        return _nearest_point_wolfe(w, scale)
    x = (weights[active] @ w[active]) / weights[active].sum()
    if float(np.sqrt(x @ x)) <= _ZERO_TOL * scale:
        return x, active
    if len(active) <= 6:
        polished, affine = _affine_projection(w[active])
        if affine.min() >= 0.0 and _is_nearest(w, polished, scale):
            return polished, active
    if _is_nearest(w, x, scale):
        return x, active
    return _nearest_point_wolfe(w, scale)


def _outside_distance_lp(w: np.ndarray, q: str) -> float:
    """min over x in conv(w) of |x|_inf (q = "cube") or |x|_1 (q = "cross"), a HiGHS LP."""
    k = len(w)
    extra = 1 if q == "cube" else 6
    cost = np.concatenate((np.zeros(k), np.ones(extra)))
    slack = -np.ones((6, 1)) if q == "cube" else -np.eye(6)
    a_ub = np.block([[w.T, slack], [-w.T, slack]])
    a_eq = np.concatenate((np.ones(k), np.zeros(extra)))[None]
    result = linprog(
        cost, A_ub=a_ub, b_ub=np.zeros(12), A_eq=a_eq, b_eq=[1.0], bounds=(0.0, None),
        method="highs",
        options={"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10},
    )
    if result.status != 0:
        raise RuntimeError(f"the {q} distance LP failed: {result.message}")
    return float(result.fun)


def _outside_distance(w: np.ndarray, nearest: np.ndarray, q: str) -> float:
    return float(np.sqrt(nearest @ nearest)) if q == "ball" else _outside_distance_lp(w, q)


def _snap(value: float, scale: float) -> float:
    return 0.0 if abs(value) <= _ZERO_TOL * scale else value


def _affine_rank(w: np.ndarray, scale: float) -> int:
    singular = np.linalg.svd(w - w.mean(axis=0), compute_uv=False)
    return int((singular > _RANK_TOL * scale).sum())


def _full_simplex(w: np.ndarray, active: np.ndarray, scale: float) -> np.ndarray | None:
    """Seven affinely independent wrench indices starting with ``active``, or None if w is flat.

    Greedily adds the wrench farthest from the affine hull of those chosen so far.
    """
    chosen = [int(i) for i in active]
    base = w[chosen[0]]
    offsets = w - base
    basis = np.linalg.qr((w[chosen[1:]] - base).T)[0] if len(chosen) > 1 else np.zeros((6, 0))
    while len(chosen) < 7:
        residual = offsets - (offsets @ basis) @ basis.T
        lengths = np.einsum("ij,ij->i", residual, residual)
        best = int(np.argmax(lengths))
        if lengths[best] <= (_RANK_TOL * scale) ** 2:
            return None
        chosen.append(best)
        basis = np.column_stack((basis, residual[best] / np.sqrt(lengths[best])))
    return np.array(chosen)


def _exact_planes(lifted: np.ndarray, vertices: np.ndarray, inside: np.ndarray) -> np.ndarray:
    """The hyperplanes ``[a, b]`` (``|a| = 1``) through each row of six ``vertices``, F x 7.

    ``lifted`` holds the wrenches with a 1 appended (K x 7). Oriented so that the lifted point
    ``inside`` (strictly inside the polytope) has ``a . x + b < 0``.
    """
    corners = lifted[vertices]  # F x 6 x 7
    planes = np.empty((len(vertices), 7))
    planes[:, :6] = np.linalg.svd(corners[:, 1:, :6] - corners[:, :1, :6])[2][:, -1]
    planes[:, 6] = -np.einsum("fij,fj->f", corners[:, :, :6], planes[:, :6]) / 6.0
    planes[planes @ inside > 0.0] *= -1.0
    return planes


def _depths(planes: np.ndarray, q: str) -> np.ndarray:
    """``-b / h_Q(a)`` of each hyperplane row ``[a, b]``: the Q-depth of the origin below it."""
    if q == "ball":
        return -planes[:, 6]
    return -planes[:, 6] / _support(planes[:, :6], q)


@lru_cache(maxsize=16)
def _vertex_hashes(k: int) -> np.ndarray:
    """Fixed pseudo-random 64-bit hashes of the wrench indices 0..k-1 (ridge keys in the EPA)."""
    hashes = np.random.default_rng(20030915).integers(0, 2**64, size=k, dtype=np.uint64,
                                                      endpoint=False)
    hashes.flags.writeable = False
    return hashes


class _FacetStructureError(Exception):
    """The expanding polytope's facet structure failed a consistency check."""


def _epa_depth(w: np.ndarray, simplex: np.ndarray, q: str, scale: float) -> float:
    """The Q-depth of the origin in conv(w), grown from a full ``simplex`` of wrenches holding it.

    Facets are simplices stored as rows: six wrench indices, the six facets across the ridges
    opposite them, and the hyperplane ``[a, b]``; a retired facet gets ``b = -inf`` (never visible)
    and depth +inf (never chosen). Raises _FacetStructureError when a consistency check fails (the
    caller falls back to Qhull).
    """
    k = len(w)
    eps = _ZERO_TOL * scale
    lifted = np.empty((k, 7))
    lifted[:, :6] = w
    lifted[:, 6] = 1.0
    inside = lifted[simplex].mean(axis=0)
    hashes = _vertex_hashes(k)
    cap = 512
    vertices = np.empty((cap, 6), dtype=np.int64)
    neighbours = np.empty((cap, 6), dtype=np.int64)
    planes = np.empty((cap, 7))
    offsets = planes[:, 6]
    depth = np.full(cap, np.inf)
    vertices[:7] = simplex[_OMIT]
    neighbours[:7] = _OMIT
    planes[:7] = _exact_planes(lifted, vertices[:7], inside)
    if (planes[:7, 6] > eps).any():
        raise _FacetStructureError("the starting simplex does not hold the origin")
    if (np.einsum("ij,ij->i", planes[:7], lifted[simplex]) > -eps).any():
        raise _FacetStructureError("the starting simplex is flat")
    depth[:7] = _depths(planes[:7], q)
    exact = set(range(7))
    count = 7
    in_polytope = np.zeros(k, dtype=bool)
    in_polytope[simplex] = True
    for _ in range(k):  # each pass returns or adds a wrench
        f = int(depth[:count].argmin())
        heights = lifted @ planes[f]
        s = int(heights.argmax())
        if heights[s] <= eps and f not in exact:
            # The winner: recompute its hyperplane from its vertices and test it again.
            plane = _exact_planes(lifted, vertices[f : f + 1], inside)
            if np.abs(plane[0, :6] - planes[f, :6]).max() > _NORMAL_DRIFT_TOL:
                raise _FacetStructureError("a propagated facet normal drifted")
            planes[f] = plane[0]
            depth[f] = _depths(plane, q)[0]
            exact.add(f)
            heights = lifted @ planes[f]
            s = int(heights.argmax())
        if heights[s] <= eps:
            return float(depth[f])
        if in_polytope[s]:
            raise _FacetStructureError("a support point beyond a facet is already a vertex")
        in_polytope[s] = True
        # Facets that see the new point, and the horizon ridges between them and the rest. (Flat
        # indices and ``take`` because row-wise fancy indexing costs several times more here.)
        gaps = planes[:count] @ lifted[s]
        seen = gaps > eps
        seen_ids = seen.nonzero()[0]
        across = neighbours.take(seen_ids, axis=0).ravel()
        horizon = (~seen.take(across)).nonzero()[0]  # flat (seen facet, slot) positions
        old = seen_ids.take(horizon // 6)
        slots = horizon % 6
        kept = across.take(horizon)
        new = len(old)
        end = count + new
        if end > cap:
            grow = max(cap, end - cap)
            vertices, neighbours, planes, depth = (
                np.concatenate((array, np.empty((grow,) + array.shape[1:], array.dtype)))
                for array in (vertices, neighbours, planes, depth)
            )
            depth[cap:] = np.inf
            offsets = planes[:, 6]
            cap += grow
        # New hyperplanes: the member of the pencil through each horizon ridge that holds the point.
        g_old = gaps.take(old)[:, None]
        g_kept = gaps.take(kept)[:, None]
        new_planes = planes[count:end]
        np.subtract(g_old * planes.take(kept, axis=0), g_kept * planes.take(old, axis=0),
                    out=new_planes)
        lengths = np.sqrt(np.einsum("ij,ij->i", new_planes[:, :6], new_planes[:, :6]))
        conditioning = lengths / (g_old - g_kept)[:, 0]
        # New facets: the ridge's five vertices and the new point last (in the slot it replaced).
        new_vertices = vertices[count:end]
        new_vertices[:] = vertices.take(old, axis=0)
        flat_slots = np.arange(0, 6 * new, 6) + slots
        new_vertices.reshape(-1)[flat_slots] = new_vertices[:, 5]
        new_vertices[:, 5] = s
        if conditioning.min() < 1e-3:
            ill = conditioning < 1e-3
            lengths[ill] = 1.0
            new_planes[ill] = _exact_planes(lifted, new_vertices[ill], inside)
            exact.update(int(i) for i in count + ill.nonzero()[0])
        new_planes /= lengths[:, None]
        depth[count:end] = _depths(new_planes, q)
        # Pair the ridges through the new point: each 4-subset of a horizon ridge is in two facets.
        # A 4-subset's key is the wrapping sum of its vertices' hashes; a collision would join four
        # equal keys and fail the check below.
        ridge_hashes = hashes.take(new_vertices[:, :5])
        keys = (ridge_hashes.sum(axis=1)[:, None] - ridge_hashes).ravel()  # new x 5, flattened
        order = keys.argsort()
        ordered = keys.take(order)
        steps = ordered[1:] != ordered[:-1]
        if len(order) % 2 or steps[0::2].any() or not steps[1::2].all():
            raise _FacetStructureError("a ridge through the new point is not shared by exactly "
                                       "two facets")
        partner = np.empty(5 * new, dtype=np.int64)
        partner[order[0::2]] = order[1::2]
        partner[order[1::2]] = order[0::2]
        new_neighbours = neighbours[count:end]
        new_neighbours[:, :5] = (partner // 5).reshape(new, 5) + count
        new_neighbours[:, 5] = kept
        # Point the kept side of each horizon ridge at its new facet.
        back = (neighbours.take(kept, axis=0) == old[:, None]).ravel().nonzero()[0]
        if len(back) != new:
            raise _FacetStructureError("a horizon ridge is not shared by exactly two facets")
        neighbours.reshape(-1)[kept * 6 + back % 6] = np.arange(count, end)
        # Retire the seen facets (offset -inf: never visible; depth inf: never chosen).
        offsets[seen_ids] = -np.inf
        depth[seen_ids] = np.inf
        count = end
    raise _FacetStructureError("the expanding polytope did not converge")


def _hull_depth(w: np.ndarray, q: str) -> float:
    """max_k b_k / h_Q(a_k) over every Qhull facet ``a_k . x + b_k <= 0`` of conv(w)."""
    equations = ConvexHull(w).equations
    return float(np.max(equations[:, 6] / _support(equations[:, :6], q)))


def wrench_q_distance(wrenches, q: str = "ball") -> float:
    """The signed Q-distance between the origin and the convex hull of ``wrenches`` (K x 6).

    Positive outside the hull (the gauge distance: Euclidean for ``q="ball"``, L∞ for ``"cube"``,
    L1 for ``"cross"``), negative inside (minus the largest ``t`` with ``t Q`` in the hull), 0 on
    the boundary and whenever the hull's affine rank is below 6 and it holds the origin. Units of
    the wrenches. :func:`q_distance` applies it to a grasp's primitive wrenches; the method is in
    the module docstring. Raises ValueError for a wrong shape, non-finite values or unknown ``q``.
    """
    return _signed_distance(_validated_wrenches(wrenches), _as_q(q))


def _signed_distance(w: np.ndarray, q: str) -> float:
    """:func:`wrench_q_distance` of checked input."""
    scale = float(np.sqrt(np.einsum("ij,ij->i", w, w).max()))
    if scale == 0.0:
        return 0.0
    nearest, active = _nearest_point(w, scale)
    if np.sqrt(nearest @ nearest) > _ZERO_TOL * scale:
        return _outside_distance(w, nearest, q)
    if len(active) > 7:  # not a basic solution: let Qhull answer
        return 0.0 if _affine_rank(w, scale) < 6 else _snap(_hull_depth(w, q), scale)
    simplex = active if len(active) == 7 else _full_simplex(w, active, scale)
    if simplex is None:
        return 0.0
    try:
        value = -_epa_depth(w, simplex, q, scale)
    except _FacetStructureError:
        value = _hull_depth(w, q)
    return _snap(value, scale)


def wrench_q_distance_reference(wrenches, q: str = "ball") -> float:
    """:func:`wrench_q_distance` with the inside case by enumerating every Qhull facet.

    The slow reference: inside or outside and the ball distance from Wolfe's nearest-point method
    (not the fast path's NNLS), the cube and cross-polytope outside distances from the same LP, the
    affine rank from a singular value decomposition, and the penetration depth as
    ``max_k b_k / h_Q(a_k)`` over all facets of ``scipy.spatial.ConvexHull`` (default options, no
    joggle). Same units and errors.
    """
    w = _validated_wrenches(wrenches)
    q = _as_q(q)
    scale = float(np.sqrt(np.einsum("ij,ij->i", w, w).max()))
    if scale == 0.0:
        return 0.0
    nearest, _ = _nearest_point_wolfe(w, scale)
    if np.sqrt(nearest @ nearest) > _ZERO_TOL * scale:
        return _outside_distance(w, nearest, q)
    if _affine_rank(w, scale) < 6:
        return 0.0
    return _snap(_hull_depth(w, q), scale)


def q_distance(points, normals, mu, *, center, torque_scale, n_edges=8, q="ball") -> float:
    """The signed Q-distance of a grasp: negative is force closure, more negative is better.

    The wrench-space distance (units of the scaled wrenches: N per unit normal force) between the
    origin and the convex hull of :func:`primitive_wrenches` (same arguments), measured with the
    unit ``q`` (``"ball"``, ``"cube"`` or ``"cross"``), see :func:`wrench_q_distance`. For the ball,
    ``-q_distance`` inside is the Ferrari-Canny epsilon. Raises ValueError naming the field for bad
    input (as :func:`primitive_wrenches`, or an unknown ``q``).
    """
    q = _as_q(q)
    w = primitive_wrenches(points, normals, mu, center=center, torque_scale=torque_scale,
                           n_edges=n_edges)
    return _signed_distance(w, q)


def q_distance_reference(points, normals, mu, *, center, torque_scale, n_edges=8,
                         q="ball") -> float:
    """As :func:`q_distance`, by full Qhull facet enumeration (slow; the tests' reference)."""
    q = _as_q(q)
    w = primitive_wrenches(points, normals, mu, center=center, torque_scale=torque_scale,
                           n_edges=n_edges)
    return wrench_q_distance_reference(w, q)


def is_force_closure(points, normals, mu, *, center, torque_scale, n_edges=8, q="ball") -> bool:
    """True if the grasp is force closure, ``q_distance(...) < 0``. Same arguments and errors."""
    arguments = dict(center=center, torque_scale=torque_scale, n_edges=n_edges, q=q)
    return q_distance(points, normals, mu, **arguments) < 0.0
