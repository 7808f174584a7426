"""Q-distance: primitive wrenches, hand-derived distances and depths, the fast method vs Qhull."""

import math

import numpy as np
import pytest

from adagrasp_drake.grasp import quality
from adagrasp_drake.grasp.quality import (
    is_force_closure,
    primitive_wrenches,
    q_distance,
    q_distance_reference,
    wrench_q_distance,
    wrench_q_distance_reference,
)

RADIUS = 0.036
"""The Φ72 sphere (m): contacts on it, torque scale 1/RADIUS."""


def unit_rows(vectors):
    vectors = np.asarray(vectors, dtype=float)
    return vectors / np.linalg.norm(vectors, axis=-1, keepdims=True)


def sphere_grasp(directions, center=(0.0, 0.0, 0.0)):
    """Contacts on the sphere at unit ``directions`` from ``center``, pushing inwards."""
    directions = unit_rows(directions)
    return np.asarray(center) + RADIUS * directions, -directions


def random_spread_directions(rng, count):
    """Directions spread over the sphere (their mean is short), so most grasps are force closure."""
    while True:
        directions = unit_rows(rng.normal(size=(count, 3)))
        if np.linalg.norm(directions.mean(axis=0)) < 0.3:
            return directions


def box_grasp(rng, count, half=(0.02, 0.03, 0.1)):
    """Random contacts on the faces of a box centred at the origin, pushing inwards."""
    half = np.asarray(half)
    faces = rng.integers(0, 6, count)
    axes, signs = faces % 3, np.where(faces < 3, 1.0, -1.0)
    points = rng.uniform(-1.0, 1.0, (count, 3)) * half
    points[np.arange(count), axes] = signs * half[axes]
    normals = np.zeros((count, 3))
    normals[np.arange(count), axes] = -signs
    return points, normals, 1.0 / np.linalg.norm(half)


def symmetric_directions(rng, count):
    """A regular polygon of contacts on a latitude circle, antipodal pairs, or axis directions."""
    kind = count % 3
    if kind == 0:
        angles = 2.0 * np.pi * np.arange(count) / count + rng.uniform(0.0, 2.0 * np.pi)
        z = rng.choice([0.0, rng.uniform(-0.6, 0.6)])
        ring = math.sqrt(1.0 - z * z)
        return np.column_stack((ring * np.cos(angles), ring * np.sin(angles), np.full(count, z)))
    if kind == 1:
        half = unit_rows(rng.normal(size=(count // 2, 3)))
        pairs = np.vstack((half, -half))
        return pairs if count % 2 == 0 else np.vstack((pairs, [0.0, 0.0, 1.0]))
    axes = np.vstack((np.eye(3), -np.eye(3)))
    return axes[rng.permutation(6)[:count]]


def rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def edges_by_the_formula(normal, mu, n_edges):
    """The cone edges written out from the formula, one at a time."""
    a = np.array([0.0, 1.0, 0.0]) if abs(normal[0]) >= 0.9 else np.array([1.0, 0.0, 0.0])
    t1 = np.cross(normal, a)
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(normal, t1)
    return [
        normal
        + mu * (math.cos(2 * math.pi * j / n_edges) * t1 + math.sin(2 * math.pi * j / n_edges) * t2)
        for j in range(n_edges)
    ]


# --- primitive wrenches ---------------------------------------------------------------------------


def test_primitive_wrenches_follow_the_formula_contact_major():
    rng = np.random.default_rng(0)
    normals = unit_rows([[0.95, 0.1, 0.3], [0.2, -0.5, 0.8], [-0.91, 0.0, 0.4]])  # two use a = e_y
    points = rng.normal(size=(3, 3)) * 0.03
    center, scale, mu = np.array([0.01, -0.02, 0.005]), 1.0 / 0.05, 0.7
    w = primitive_wrenches(points, normals, mu, center=center, torque_scale=scale, n_edges=5)
    assert w.shape == (15, 6)
    for i, (p, n) in enumerate(zip(points, normals)):
        for j, f in enumerate(edges_by_the_formula(n, mu, 5)):
            expected = np.concatenate((f, scale * np.cross(p - center, f)))
            # The same edges up to rounding (the code combines generators by a BLAS product, in
            # another order; components up to 1.4, so 1e-14 was only ~45 ulps).
            np.testing.assert_allclose(w[i * 5 + j], expected, rtol=0, atol=1e-12)


def test_cone_edges_have_unit_normal_component_and_tangential_length_mu():
    rng = np.random.default_rng(1)
    normals = unit_rows(rng.normal(size=(20, 3)))
    w = primitive_wrenches(
        np.zeros((20, 3)), normals, 0.4, center=np.zeros(3), torque_scale=1.0, n_edges=7
    )
    forces = w[:, :3].reshape(20, 7, 3)
    along = np.einsum("ijk,ik->ij", forces, normals)
    # Unit normal part and tangential length mu, up to rounding (sums in SIMD/BLAS order).
    np.testing.assert_allclose(along, 1.0, rtol=0, atol=1e-12)
    tangential = forces - along[..., None] * normals[:, None, :]
    np.testing.assert_allclose(np.linalg.norm(tangential, axis=2), 0.4, rtol=0, atol=1e-12)


# --- distances derived by hand -------------------------------------------------------------------


@pytest.mark.parametrize("q", quality.Q_SHAPES)
def test_all_normals_up_symmetric_grasp_is_exactly_one_away(q):
    # Every edge has f_z = 1, so every point of W has x_fz = 1 and |x| >= 1 in any of the norms; the
    # contacts' cone centres [e_z ; l r_i x e_z] average to [e_z ; 0] because the r_i x e_z cancel,
    # and that point (norm 1 in L2, L1 and L∞) is in W. So dQ = 1 exactly.
    points = np.array([[0.02, 0, -0.03], [-0.02, 0, -0.03], [0, 0.02, -0.03], [0, -0.02, -0.03]])
    normals = np.tile([0.0, 0.0, 1.0], (4, 1))
    d = q_distance(points, normals, 0.8, center=np.zeros(3), torque_scale=1 / RADIUS, q=q)
    assert d == pytest.approx(1.0, abs=1e-12)


def test_normals_within_a_narrow_upward_cone_are_at_least_the_smallest_lift_away():
    # With normals within 20° of +z and mu = 0.2 every edge has f_z >= cos 20° - 0.2 sin 20° > 0:
    # the hyperplane x_fz = min f_z separates, so dQ >= min f_z.
    rng = np.random.default_rng(2)
    for _ in range(50):
        tilt = np.radians(rng.uniform(0, 20, 5))
        azimuth = rng.uniform(0, 2 * np.pi, 5)
        sin = np.sin(tilt)
        normals = np.column_stack((sin * np.cos(azimuth), sin * np.sin(azimuth), np.cos(tilt)))
        points = rng.normal(size=(5, 3)) * 0.02
        w = primitive_wrenches(points, normals, 0.2, center=np.zeros(3), torque_scale=1 / RADIUS)
        d = q_distance(points, normals, 0.2, center=np.zeros(3), torque_scale=1 / RADIUS)
        assert d >= w[:, 2].min() - 1e-12
        assert w[:, 2].min() > 0.7


@pytest.mark.parametrize("mu, n_edges", [(0.95, 8), (0.065, 6), (0.42, 6), (0.555, 8), (1.0, 3)])
def test_single_contact_through_the_centre_is_exactly_one_away(mu, n_edges):
    # r ∥ n, so w_j = [n ; 0] + mu [e_j ; l r x e_j] with the second part orthogonal to [n ; 0] and
    # summing to zero over j: the nearest point is [n ; 0], at distance 1. (SciPy's NNLS stops at a
    # suboptimal point on exactly these inputs; the certificate check must catch it.)
    points, normals = sphere_grasp([[0.3, -0.8, 0.5]])
    d = q_distance(
        points, normals, mu, center=np.zeros(3), torque_scale=1 / RADIUS, n_edges=n_edges
    )
    assert d == pytest.approx(1.0, abs=1e-12)


def test_two_antipodal_contacts_are_exactly_on_the_boundary():
    # Each contact's edges lie in a 2-D affine plane (affine in cos θ, sin θ), so two contacts span
    # at most 2 + 2 + 1 = 5 dimensions: W is flat in R^6 and never force closure. Antipodal, the two
    # cone centres [±n ; 0] average to the origin, so the origin is in W: dQ = 0 exactly.
    points, normals = sphere_grasp([[1.0, 2.0, -0.5], [-1.0, -2.0, 0.5]])
    # exact: the origin is within 1e-16 of W (snap tolerance 1e-12 x scale) and W is flat
    # (6th singular value 1e-16 against the 1e-9 rank tolerance), so the code returns 0.0.
    for q in quality.Q_SHAPES:
        d = q_distance(points, normals, 0.7, center=np.zeros(3), torque_scale=1 / RADIUS, q=q)
        assert d == 0.0
    assert not is_force_closure(points, normals, 0.7, center=np.zeros(3), torque_scale=1 / RADIUS)


def test_two_contacts_are_never_force_closure():
    # As above W is at most 5-D: dQ = 0 when the line between the contacts lies in both (linearised)
    # cones, so the origin is in W; dQ > 0 otherwise.
    rng = np.random.default_rng(3)
    outcomes = set()
    for _ in range(300):
        points, normals = sphere_grasp(rng.normal(size=(2, 3)))
        mu = rng.uniform(0.2, 1.0)
        d = q_distance(points, normals, mu, center=np.zeros(3), torque_scale=1 / RADIUS)
        assert d >= 0.0
        outcomes.add(d == 0.0)  # exact: a flat W holding the origin gets 0.0 by an explicit branch
    assert outcomes == {True, False}


def test_two_contacts_whose_line_leaves_both_cones_are_strictly_outside():
    # 90° apart on the sphere the connecting line is 45° off each normal, beyond atan(0.2) = 11°.
    points, normals = sphere_grasp([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    assert q_distance(points, normals, 0.2, center=np.zeros(3), torque_scale=1 / RADIUS) > 0.1


def cube_frictionless_grasp(half, offset):
    """Four frictionless contacts per cube face, at its centre ± offset along each in-face axis."""
    points, normals = [], []
    for axis in range(3):
        for sign in (1.0, -1.0):
            for other in [a for a in range(3) if a != axis]:
                for side in (1.0, -1.0):
                    p = np.zeros(3)
                    p[axis], p[other] = sign * half, side * offset
                    n = np.zeros(3)
                    n[axis] = -sign
                    points.append(p)
                    normals.append(n)
    return np.array(points), np.array(normals)


@pytest.mark.parametrize("q, depth", [("ball", 1 / math.sqrt(3)), ("cube", 1 / 3), ("cross", 1.0)])
def test_frictionless_cube_grasp_has_the_derived_depth(q, depth):
    # The contact on face +x at (a, y, z) gives [-e_x ; l (0, -z, y)]:
    # W = conv{s e_fk + c σ e_τl, l != k} with c = l d, so h_W(u) = max_k (|u_fk| + c max_{l != k}
    # |u_τl|). For c <= 1 the minimum of h_W over unit u (ball) is c / √3 at u = (0 ; 1, 1, 1) / √3;
    # over |u|_1 = 1 (cube Q) it is c / 3; the cross-polytope's vertices c e_τl are in W (the mean
    # of ±e_fk + c e_τl), and no more: depth c.
    half, offset = 0.05, 0.02
    scale = 1 / (math.sqrt(3) * half)  # rho = the cube's corner distance
    c = scale * offset
    points, normals = cube_frictionless_grasp(half, offset)
    d = q_distance(points, normals, 0.0, center=np.zeros(3), torque_scale=scale, n_edges=4, q=q)
    assert d == pytest.approx(-c * depth, abs=1e-12)


@pytest.mark.parametrize("q, depth", [("ball", 1 / math.sqrt(6)), ("cube", 1 / 6), ("cross", 1.0)])
def test_shifted_cross_polytope_has_the_derived_depth(q, depth):
    # W = δ + conv{±e_i}: facets s . (x - δ) <= 1 for sign vectors s, so with |a| = 1 the offsets
    # are b = -(1 + s . δ) / √6 and min_s (1 + s . δ) = 1 - |δ|_1; h_Q(s / √6) is 1 (ball), √6
    # (cube), 1/√6 (cross).
    shift = np.array([0.1, -0.05, 0.2, 0.0, 0.03, -0.12])
    w = np.vstack((np.eye(6), -np.eye(6))) + shift
    expected = -(1.0 - np.abs(shift).sum()) * depth
    assert wrench_q_distance(w, q) == pytest.approx(expected, abs=1e-12)
    assert wrench_q_distance_reference(w, q) == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize("q", quality.Q_SHAPES)
def test_hypercube_around_the_origin_has_depth_one(q):
    corners = np.array(np.meshgrid(*[[-1.0, 1.0]] * 6)).reshape(6, -1).T
    assert wrench_q_distance(corners, q) == pytest.approx(-1.0, abs=1e-12)


@pytest.mark.parametrize("q", quality.Q_SHAPES)
def test_cross_polytope_two_away_is_at_distance_one(q):
    # The nearest point of 2 e_1 + conv{±e_i} is the vertex e_1: distance 1 in L2, L∞ and L1.
    w = np.vstack((np.eye(6), -np.eye(6))) + 2.0 * np.eye(6)[0]
    assert wrench_q_distance(w, q) == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize("q", quality.Q_SHAPES)
def test_origin_on_a_facet_of_a_full_hull_gives_exactly_zero(q):
    # |δ|_1 = 1: the origin lies on the facet with s = (-1, -1, 0...) of δ + conv{±e_i}.
    w = np.vstack((np.eye(6), -np.eye(6))) + np.array([0.5, 0.5, 0.0, 0.0, 0.0, 0.0])
    # exact: the raw depth is ~1e-16, far inside the 1e-12 x scale band the code snaps to 0.0
    assert wrench_q_distance(w, q) == 0.0


def test_origin_on_the_boundary_of_a_full_rank_grasp_hull_gives_exactly_zero():
    # Frictionless: a vertical antipodal pair gives [0, 0, ∓1 ; 0] (the origin is their mean), every
    # other normal has n_x > 0, so f_x >= 0 on all of W: the origin is on the boundary. Rank 6.
    s = 1 / math.sqrt(2)
    points = np.array(
        [[0, 0, 0.05], [0, 0, -0.05], [-0.05, 0.01, 0.02], [-0.05, -0.02, -0.01],
         [-0.04, 0.03, 0.0], [-0.04, 0.0, 0.03], [-0.03, -0.03, -0.03]]
    )
    normals = np.array(
        [[0, 0, -1], [0, 0, 1], [1, 0, 0], [s, s, 0], [s, -s, 0], [s, 0, s], [s, 0, -s]]
    )
    w = primitive_wrenches(points, normals, 0.0, center=np.zeros(3), torque_scale=20.0, n_edges=3)
    assert np.linalg.matrix_rank(w[::3] - w[0]) == 6
    # exact: the raw depth is ~1e-17, far inside the 1e-12 x scale band the code snaps to 0.0
    for q in quality.Q_SHAPES:
        assert q_distance(points, normals, 0.0, center=np.zeros(3), torque_scale=20.0, q=q) == 0.0
    assert not is_force_closure(points, normals, 0.0, center=np.zeros(3), torque_scale=20.0)


def test_frictionless_contacts_at_the_poles_are_degenerate_zero():
    # Six pure forces ±e_x, ±e_y, ±e_z (the normals pass through the centre): the origin is in W but
    # the affine rank is 3, so dQ = 0 exactly.
    points, normals = sphere_grasp(np.vstack((np.eye(3), -np.eye(3))))
    # exact: the code returns 0.0 for an affine rank below 6 (here 3, singular values 0 vs 4)
    assert q_distance(points, normals, 0.0, center=np.zeros(3), torque_scale=1 / RADIUS) == 0.0


def test_spread_grasp_is_force_closure_and_grows_more_negative_with_friction():
    points, normals = sphere_grasp(np.vstack((np.eye(3), -np.eye(3))) + 0.1)
    arguments = dict(center=np.zeros(3), torque_scale=1 / RADIUS)
    depths = [q_distance(points, normals, mu, **arguments) for mu in (0.2, 0.5, 1.0)]
    assert depths[0] < 0.0
    assert depths[0] > depths[1] > depths[2]
    assert is_force_closure(points, normals, 0.2, center=np.zeros(3), torque_scale=1 / RADIUS)


# --- the fast method against full facet enumeration ----------------------------------------------


def random_case(rng, index):
    """A random grasp to compare on: (points, normals, mu, center, torque_scale, n_edges, q)."""
    count, n_edges = int(rng.integers(3, 7)), int(rng.integers(4, 9))
    mu = float(rng.uniform(0.2, 1.0))
    kind = index % 4
    if kind == 0:
        points, normals = sphere_grasp(random_spread_directions(rng, count))
        scale = 1 / RADIUS
    elif kind == 1:
        points, normals = sphere_grasp(rng.normal(size=(count, 3)))
        scale = 1 / RADIUS
    elif kind == 2:
        points, normals, scale = box_grasp(rng, count)
    else:
        points, normals = sphere_grasp(symmetric_directions(rng, count))
        scale = 1 / RADIUS
    center = rng.normal(size=3) * 0.004 if rng.random() < 0.5 else np.zeros(3)
    q = ("ball", "ball", "ball", "cube", "cross")[index % 5]
    return points, normals, mu, center, scale, n_edges, q


def test_fast_method_equals_facet_enumeration_on_2000_random_grasps():
    rng = np.random.default_rng(2003)
    closure, boundary, outside = 0, 0, 0
    for index in range(2000):
        points, normals, mu, center, scale, n_edges, q = random_case(rng, index)
        arguments = dict(center=center, torque_scale=scale, n_edges=n_edges, q=q)
        fast = q_distance(points, normals, mu, **arguments)
        reference = q_distance_reference(points, normals, mu, **arguments)
        assert fast == pytest.approx(reference, abs=1e-9), (index, q)
        closure += reference < 0
        # exact: boundary cases get 0.0 by the rank branch or the snap (raw values ~1e-17)
        boundary += reference == 0
        outside += reference > 0
    assert closure > 1000 and outside > 300 and boundary >= 10


def test_fast_method_equals_facet_enumeration_for_large_grasps():
    rng = np.random.default_rng(12)
    for _ in range(6):
        points, normals = sphere_grasp(random_spread_directions(rng, 10))
        arguments = dict(center=np.zeros(3), torque_scale=1 / RADIUS, n_edges=12)
        assert q_distance(points, normals, 0.6, **arguments) == pytest.approx(
            q_distance_reference(points, normals, 0.6, **arguments), abs=1e-9
        )


def test_qhull_answers_when_the_expanding_polytope_fails_a_check(monkeypatch):
    def failing(*_):
        raise quality._FacetStructureError("forced")

    points, normals = sphere_grasp(np.vstack((np.eye(3), -np.eye(3))) + 0.1)
    expected = q_distance(points, normals, 0.5, center=np.zeros(3), torque_scale=1 / RADIUS)
    monkeypatch.setattr(quality, "_epa_depth", failing)
    fallback = q_distance(points, normals, 0.5, center=np.zeros(3), torque_scale=1 / RADIUS)
    assert fallback == pytest.approx(expected, abs=1e-12)


def test_nnls_and_wolfe_nearest_points_agree_outside():
    rng = np.random.default_rng(4)
    for _ in range(300):
        points, normals = sphere_grasp(rng.normal(size=(int(rng.integers(1, 6)), 3)))
        mu = rng.uniform(0, 1)
        w = primitive_wrenches(points, normals, mu, center=np.zeros(3), torque_scale=1 / RADIUS)
        scale = float(np.linalg.norm(w, axis=1).max())
        fast, _ = quality._nearest_point(w, scale)
        wolfe, _ = quality._nearest_point_wolfe(w, scale)
        assert np.linalg.norm(fast) == pytest.approx(np.linalg.norm(wolfe), abs=1e-12)
        if np.linalg.norm(fast) > 1e-9:  # the separation certificate of a nearest point
            assert (w @ fast).min() >= fast @ fast - 1e-12


# --- invariance ----------------------------------------------------------------------------------


def test_ball_distance_is_invariant_under_rotating_the_wrench_set():
    rng = np.random.default_rng(5)
    for index in range(200):
        points, normals, mu, center, scale, n_edges, _ = random_case(rng, index)
        w = primitive_wrenches(
            points, normals, mu, center=center, torque_scale=scale, n_edges=n_edges
        )
        r = rotation(rng)
        rotated = np.hstack((w[:, :3] @ r.T, w[:, 3:] @ r.T))
        assert wrench_q_distance(rotated) == pytest.approx(wrench_q_distance(w), abs=1e-9)


def test_ball_distance_is_invariant_under_a_rigid_motion_of_the_grasp():
    # A rotation about x keeps the cone-frame rule (a = e_x while |n_x| < 0.9, and R e_x = e_x), so
    # the rotated grasp has the rotated edges; a general rotation turns each linearised cone about
    # its normal, a different (equally valid) linearisation.
    rng = np.random.default_rng(6)
    checked = 0
    for index in range(400):
        points, normals, mu, center, scale, n_edges, _ = random_case(rng, index)
        if np.abs(normals[:, 0]).max() >= 0.9:
            continue
        angle = rng.uniform(0, 2 * np.pi)
        cos, sin = math.cos(angle), math.sin(angle)
        r = np.array([[1, 0, 0], [0, cos, -sin], [0, sin, cos]])
        shift = rng.normal(size=3) * 0.1
        moved = dict(center=center @ r.T + shift, torque_scale=scale, n_edges=n_edges)
        original = q_distance(
            points, normals, mu, center=center, torque_scale=scale, n_edges=n_edges
        )
        moved_distance = q_distance(points @ r.T + shift, normals @ r.T, mu, **moved)
        assert moved_distance == pytest.approx(original, abs=1e-9)
        checked += 1
    assert checked > 150


@pytest.mark.parametrize("q", ["cube", "cross"])
def test_cube_and_cross_distances_are_invariant_under_translation(q):
    rng = np.random.default_rng(7)
    for index in range(150):
        points, normals, mu, center, scale, n_edges, _ = random_case(rng, index)
        shift = rng.normal(size=3)
        arguments = dict(torque_scale=scale, n_edges=n_edges, q=q)
        original = q_distance(points, normals, mu, center=center, **arguments)
        moved = q_distance(points + shift, normals, mu, center=center + shift, **arguments)
        assert moved == pytest.approx(original, abs=1e-9)


# --- bad input -----------------------------------------------------------------------------------

GOOD = dict(points=np.zeros((3, 3)), normals=np.tile([0.0, 0.0, 1.0], (3, 1)), mu=0.5)


@pytest.mark.parametrize(
    "change, field",
    [
        (dict(points=np.zeros((3, 2))), "points"),
        (dict(points=np.zeros(3)), "points"),
        (dict(points=np.zeros((0, 3)), normals=np.zeros((0, 3))), "points"),
        (dict(normals=np.tile([0.0, 0.0, 1.0], (2, 1))), "normals"),
        (dict(normals=np.tile([0.0, 0.0, 1.1], (3, 1))), "normals"),
        (dict(normals=np.tile([0.0, 0.0, 1.0 + 2e-6], (3, 1))), "normals"),
        (dict(points=np.full((3, 3), np.nan)), "points"),
        (dict(mu=-0.1), "mu"),
        (dict(mu=float("inf")), "mu"),
        (dict(mu="slippery"), "mu"),
    ],
)
def test_bad_contacts_are_rejected_naming_the_field(change, field):
    arguments = {**GOOD, **change}
    with pytest.raises(ValueError, match=rf"^{field}\b"):
        q_distance(**arguments, center=np.zeros(3), torque_scale=1.0)


@pytest.mark.parametrize(
    "change, field",
    [
        (dict(n_edges=2), "n_edges"),
        (dict(n_edges=4.0), "n_edges"),
        (dict(q="sphere"), "q"),
        (dict(torque_scale=0.0), "torque_scale"),
        (dict(torque_scale=float("nan")), "torque_scale"),
        (dict(center=np.zeros(2)), "center"),
    ],
)
def test_bad_options_are_rejected_naming_the_field(change, field):
    arguments = {**dict(center=np.zeros(3), torque_scale=1.0), **change}
    with pytest.raises(ValueError, match=rf"^{field}\b"):
        q_distance(GOOD["points"], GOOD["normals"], GOOD["mu"], **arguments)


def test_bad_wrench_sets_are_rejected_naming_the_field():
    with pytest.raises(ValueError, match=r"^wrenches\b"):
        wrench_q_distance(np.zeros((4, 5)))
    with pytest.raises(ValueError, match=r"^q\b"):
        wrench_q_distance(np.eye(6), q="ellipsoid")


def test_normals_within_tolerance_are_accepted_and_renormalised():
    normals = np.tile([0.0, 0.0, 1.0 + 5e-7], (3, 1))
    w = primitive_wrenches(
        GOOD["points"], normals, 0.5, center=np.zeros(3), torque_scale=1.0, n_edges=4
    )
    np.testing.assert_allclose(w[:, 2], 1.0, atol=1e-15)
