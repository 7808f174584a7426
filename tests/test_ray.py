"""Tests of ray casting on the objects: ObjectModel.ray_intersection and ray_intersection_world."""

import math

import numpy as np
import pytest
from object_samples import ONE_PER_KIND
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RigidTransform, RotationMatrix

from adagrasp_drake import objects
from adagrasp_drake.objects import RayHit, ray_intersection_world

EDGE_MARGIN = 1e-3
"""Targets on the surface are kept only if they are at least this far (m) from any edge or apex."""
ROUNDING_M = 1e-12
"""Tolerance (m, or for unit normals dimensionless) on a hit computed in floating point against a
hand-computed one: far above rounding (~1e-17 m on these ~0.1 m shapes, times a few operations of
normalisation, BLAS dot products and square roots that round differently on other CPUs), far below
any geometric error; it is also the ray code's own 1e-12 m surface tolerance."""


def _random_poses(seed, n):
    """The identity and ``n - 1`` random poses: uniform rotations, translations within 0.5 m."""
    rng = np.random.default_rng(seed)
    poses = [RigidTransform()]
    for _ in range(n - 1):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        rotation = RotationMatrix(Quaternion(q))
        poses.append(RigidTransform(rotation, rng.uniform(-0.5, 0.5, size=3)))
    return poses


def _surface_targets(obj, rng, n):
    """Random surface points (m, in O) at least EDGE_MARGIN from every edge, with their normals.

    Projects a cloud around the object onto its surface with ``closest_surface_point`` and keeps a
    point q with normal n only if q - margin * n is exactly margin deep with the same normal, which
    fails next to an edge (another face is nearer) or the apex of a cone.
    """
    rho = obj.max_distance_from_com
    cloud = obj.p_OCm + rng.uniform(-1.5 * rho, 1.5 * rho, size=(n, 3))
    targets, normals = obj.closest_surface_point(cloud)
    probes = targets - EDGE_MARGIN * normals
    depth = obj.signed_distance(probes)
    _, probe_normals = obj.closest_surface_point(probes)
    keep = (np.abs(depth + EDGE_MARGIN) < 1e-12) & np.all(
        np.abs(probe_normals - normals) < 1e-12, axis=1
    )
    return targets[keep], normals[keep]


def _arriving_direction(rng, normal):
    """A random unit vector u with u · normal > 0.3: the ray comes from ``q + L u`` along ``-u``."""
    while True:
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        if u @ normal > 0.3:
            return u


# --- random rays from outside ---------------------------------------------------------------------


@pytest.mark.parametrize("name", ONE_PER_KIND)
def test_rays_from_outside_hit_the_first_surface_crossing_at_any_pose(name):
    obj = objects.get(name)
    rng = np.random.default_rng(sum(map(ord, name)))
    checked = 0
    for X_WO in _random_poses(seed=len(name), n=4):
        X_OW = X_WO.inverse()
        R_WO = X_WO.rotation().matrix()
        targets, normals = _surface_targets(obj, rng, 150)
        assert len(targets) >= 20
        for q, n in zip(targets, normals):
            u = _arriving_direction(rng, n)
            distance = rng.uniform(0.05, 0.3)
            origin_O = q + distance * u
            length = rng.choice([1e-3, 1.0, 250.0])
            hit = ray_intersection_world(obj, X_WO, X_WO.multiply(origin_O), -length * (R_WO @ u))
            assert isinstance(hit, RayHit)
            assert not hit.from_inside
            point_O = X_OW.multiply(hit.point)
            assert abs(obj.signed_distance(point_O)) <= 1e-12
            np.testing.assert_allclose(point_O, q, rtol=0.0, atol=1e-12)
            assert hit.t == pytest.approx(distance, abs=1e-12)
            np.testing.assert_allclose(hit.normal, R_WO @ n, rtol=0.0, atol=1e-9)
            before = origin_O - np.outer(np.linspace(0.0, hit.t, 200, endpoint=False), u)
            assert np.all(obj.signed_distance(before) > 0.0)
            checked += 1
    assert checked >= 100


@pytest.mark.parametrize("name", ONE_PER_KIND)
def test_random_rays_miss_only_if_no_point_along_them_is_in_the_solid(name):
    obj = objects.get(name)
    rho = obj.max_distance_from_com
    rng = np.random.default_rng(3 + len(name))
    misses = hits = 0
    for _ in range(300):
        u = rng.normal(size=3)
        origin = obj.p_OCm + rng.uniform(1.05, 3.0) * rho * u / np.linalg.norm(u)
        direction = obj.p_OCm - origin + rng.uniform(-1.5 * rho, 1.5 * rho, size=3)
        direction /= np.linalg.norm(direction)
        hit = obj.ray_intersection(origin, direction)
        reach = np.linalg.norm(origin - obj.p_OCm) + rho
        along = origin + np.outer(np.linspace(0.0, reach, 4000), direction)
        if hit is None:
            assert np.all(obj.signed_distance(along) > 0.0)
            misses += 1
        else:
            assert not hit.from_inside
            assert abs(obj.signed_distance(hit.point)) <= 1e-12
            # the code normalises the direction again, which may round to another unit vector
            np.testing.assert_allclose(hit.point, origin + hit.t * direction, rtol=0.0,
                                       atol=ROUNDING_M)
            before = origin + np.outer(np.linspace(0.0, hit.t, 400, endpoint=False), direction)
            assert np.all(obj.signed_distance(before) > 0.0)
            hits += 1
    assert misses >= 20 and hits >= 20


@pytest.mark.parametrize("name", ONE_PER_KIND)
def test_object_frame_and_world_frame_at_identity_give_the_same_hit(name):
    obj = objects.get(name)
    origin, direction = obj.p_OCm + [0.21, -0.13, 0.07], [-0.21, 0.13, -0.07]
    local = obj.ray_intersection(origin, direction)
    world = ray_intersection_world(obj, RigidTransform(), origin, direction)
    # Not bit-identical: the world path normalises the direction twice (np.linalg.norm goes
    # through BLAS ddot, whose kernel and rounding depend on the CPU).
    assert local.face == world.face
    assert world.t == pytest.approx(local.t, abs=ROUNDING_M)  # m: the same hit, up to rounding
    np.testing.assert_allclose(world.point, local.point, rtol=0.0, atol=ROUNDING_M)
    np.testing.assert_allclose(world.normal, local.normal, rtol=0.0, atol=ROUNDING_M)


# --- hand-computed hits ---------------------------------------------------------------------------


@pytest.mark.parametrize("z", [0.001, 0.07, 0.199])
def test_ray_along_minus_x_hits_a_cylinder_side_at_its_radius(z):
    cylinder = objects.get("cylinder_d40_h200")
    hit = cylinder.ray_intersection([0.5, 0.0, z], [-1.0, 0.0, 0.0])
    assert hit.face == "side" and not hit.from_inside
    assert hit.t == pytest.approx(0.48, abs=ROUNDING_M)  # m: a root of the quadratic (sqrt)
    np.testing.assert_allclose(hit.point, [0.02, 0.0, z], rtol=0.0, atol=ROUNDING_M)
    # exact up to 1e-15: on the x axis hypot(x, 0) = |x|, so the normal is h/h = 1 and 0/h = 0
    np.testing.assert_allclose(hit.normal, [1.0, 0.0, 0.0], rtol=0.0, atol=1e-15)


def test_off_axis_ray_hits_a_cylinder_side_where_the_chord_says():
    cylinder = objects.get("cylinder_d40_h200")
    hit = cylinder.ray_intersection([0.5, 0.012, 0.1], [-2.0, 0.0, 0.0])
    np.testing.assert_allclose(hit.point, [0.016, 0.012, 0.1], rtol=0.0, atol=ROUNDING_M)
    np.testing.assert_allclose(hit.normal, [0.8, 0.6, 0.0], rtol=0.0, atol=ROUNDING_M)
    assert hit.t == pytest.approx(0.484, abs=ROUNDING_M)


def test_vertical_rays_hit_the_cylinder_caps():
    cylinder = objects.get("cylinder_d40_h200")
    # exact up to 1e-15: an axis-aligned unit direction, so t is one subtraction (0.2 - 0.5,
    # 0 - 0.5) over a rate of exactly -1; the cap normals are constants the code assigns.
    top = cylinder.ray_intersection([0.01, -0.01, 0.5], [0.0, 0.0, -1.0])
    assert top.face == "top" and top.t == pytest.approx(0.3, abs=1e-15)
    np.testing.assert_array_equal(top.normal, [0.0, 0.0, 1.0])
    bottom = cylinder.ray_intersection([0.01, -0.01, -0.5], [0.0, 0.0, 1.0])
    assert bottom.face == "bottom" and bottom.t == pytest.approx(0.5, abs=1e-15)
    np.testing.assert_array_equal(bottom.normal, [0.0, 0.0, -1.0])


def test_diagonal_ray_hits_a_cone_side_at_the_computed_point():
    # Cone a = 0.03, h = 0.1: side x = 0.03 - 0.3 z. The ray (0.1 - s, 0, 0.1 - s) meets it at
    # s = 1/13.
    cone = objects.get("cone_d60_h100")
    hit = cone.ray_intersection([0.1, 0.0, 0.1], [-1.0, 0.0, -1.0])
    s = 0.1 / 1.3
    np.testing.assert_allclose(hit.point, [0.1 - s, 0.0, 0.1 - s], rtol=0.0, atol=ROUNDING_M)
    assert hit.t == pytest.approx(s * math.sqrt(2.0), abs=ROUNDING_M)
    slant = math.hypot(0.1, 0.03)
    np.testing.assert_allclose(hit.normal, [0.1 / slant, 0.0, 0.03 / slant], rtol=0.0,
                               atol=ROUNDING_M)
    assert hit.face == "side"


def test_horizontal_off_axis_ray_hits_a_cone_side_on_its_circle():
    cone = objects.get("cone_d60_h100")
    radius = 0.03 * (1.0 - 0.04 / 0.1)
    hit = cone.ray_intersection([0.2, 0.01, 0.04], [-1.0, 0.0, 0.0])
    x = math.sqrt(radius**2 - 0.01**2)
    np.testing.assert_allclose(hit.point, [x, 0.01, 0.04], rtol=0.0, atol=ROUNDING_M)
    slant = math.hypot(0.1, 0.03)
    expected = [0.1 * x / radius / slant, 0.1 * 0.01 / radius / slant, 0.03 / slant]
    np.testing.assert_allclose(hit.normal, expected, rtol=0.0, atol=ROUNDING_M)


def test_ray_down_the_axis_hits_a_cones_apex_labelled_side():
    cone = objects.get("cone_d60_h100")
    hit = cone.ray_intersection([0.0, 0.0, 0.3], [0.0, 0.0, -1.0])
    assert hit.face == "side" and not hit.from_inside
    assert hit.t == pytest.approx(0.2, abs=ROUNDING_M)
    np.testing.assert_allclose(hit.point, [0.0, 0.0, 0.1], rtol=0.0, atol=ROUNDING_M)
    assert np.linalg.norm(hit.normal) == pytest.approx(1.0, abs=ROUNDING_M)  # hypot, BLAS norm


@pytest.mark.parametrize("azimuth", [0.0, 1.234, 4.0])
def test_a_ray_along_a_cones_slant_line_touches_it_first_at_the_rim_or_the_apex(azimuth):
    cone = objects.get("cone_d60_h100")
    rim = np.array([0.03 * math.cos(azimuth), 0.03 * math.sin(azimuth), 0.0])
    up_the_slant = np.array([0.0, 0.0, 0.1]) - rim
    rising = cone.ray_intersection(rim - 2.0 * up_the_slant, up_the_slant)
    assert rising.face == "bottom"
    np.testing.assert_allclose(rising.point, rim, rtol=0.0, atol=ROUNDING_M)
    falling = cone.ray_intersection(rim + 3.0 * up_the_slant, -up_the_slant)
    assert falling.face == "side"
    np.testing.assert_allclose(falling.point, [0.0, 0.0, 0.1], rtol=0.0, atol=ROUNDING_M)
    assert falling.t == pytest.approx(2.0 * np.linalg.norm(up_the_slant), abs=ROUNDING_M)
    outward = np.array([math.cos(azimuth), math.sin(azimuth), 0.0])
    beside = rim + 1e-9 * outward - 2.0 * up_the_slant
    assert cone.ray_intersection(beside, up_the_slant) is None


def test_a_ray_along_an_inverted_frustums_slant_line_touches_it_first_at_the_bottom_rim():
    cup = objects.get("frustum_d40_d70_h90")
    rim = np.array([0.02, 0.0, 0.0])
    up_the_slant = np.array([0.015, 0.0, 0.09])
    rising = cup.ray_intersection(rim - up_the_slant, up_the_slant)
    assert rising.face == "bottom"
    np.testing.assert_allclose(rising.point, rim, rtol=0.0, atol=ROUNDING_M)
    falling = cup.ray_intersection(rim + 2.0 * up_the_slant, -up_the_slant)
    assert falling.face == "top"
    np.testing.assert_allclose(falling.point, rim + up_the_slant, rtol=0.0, atol=ROUNDING_M)


def test_vertical_rays_hit_an_inverted_frustums_side_from_below_and_its_top_from_above():
    # Cup a = 0.02, b = 0.035, h = 0.09: radius 0.03 at z = 0.09 * 0.01 / 0.015 = 0.06; the apex
    # is below O.
    cup = objects.get("frustum_d40_d70_h90")
    side = cup.ray_intersection([0.03, 0.0, -0.1], [0.0, 0.0, 1.0])
    assert side.face == "side"
    np.testing.assert_allclose(side.point, [0.03, 0.0, 0.06], rtol=0.0, atol=ROUNDING_M)
    slant = math.hypot(0.09, 0.015)
    np.testing.assert_allclose(side.normal, [0.09 / slant, 0.0, -0.015 / slant], rtol=0.0,
                               atol=ROUNDING_M)
    top = cup.ray_intersection([0.03, 0.0, 0.5], [0.0, 0.0, -1.0])
    # exact up to 1e-15: t = 0.5 - 0.09 over a rate of exactly -1; the code assigns the normal
    assert top.face == "top" and top.t == pytest.approx(0.41, abs=1e-15)
    np.testing.assert_array_equal(top.normal, [0.0, 0.0, 1.0])


def test_vertical_ray_down_hits_a_narrowing_frustums_side_where_its_radius_matches():
    # a = 0.03, b = 0.015, h = 0.1: radius 0.02 at z = 0.1 * (0.03 - 0.02) / 0.015.
    frustum = objects.get("frustum_d60_d30_h100")
    hit = frustum.ray_intersection([0.0, 0.02, 0.3], [0.0, 0.0, -1.0])
    assert hit.face == "side"
    np.testing.assert_allclose(hit.point, [0.0, 0.02, 0.1 / 1.5], rtol=0.0, atol=ROUNDING_M)
    slant = math.hypot(0.1, 0.015)
    np.testing.assert_allclose(hit.normal, [0.0, 0.1 / slant, 0.015 / slant], rtol=0.0,
                               atol=ROUNDING_M)


def test_slanted_ray_hits_a_cuboid_top_face_at_the_computed_point():
    cuboid = objects.get("cuboid_40x60x200")
    direction = np.array([0.02, 0.03, -1.0])
    hit = cuboid.ray_intersection([0.01, -0.02, 0.5], direction)
    assert hit.face == "top" and not hit.from_inside
    np.testing.assert_allclose(hit.point, [0.016, -0.011, 0.2], rtol=0.0, atol=ROUNDING_M)
    # t: the code normalises the direction its own way (scaled, then BLAS norm)
    assert hit.t == pytest.approx(0.3 * np.linalg.norm(direction), abs=ROUNDING_M)
    np.testing.assert_array_equal(hit.normal, [0.0, 0.0, 1.0])  # exact: the code assigns it


def test_cuboid_side_labels_follow_the_cross_section_normals():
    cuboid = objects.get("cuboid_40x60x200")
    section = cuboid.cross_section(0.1)
    for k, normal in enumerate(section.normals):
        origin = np.append(0.5 * normal, 0.1)
        hit = cuboid.ray_intersection(origin, np.append(-normal, 0.0))
        assert hit.face == f"side_{k}"
        # exact: the hit's normal is the section's (1, 0)-style normal copied, and with an
        # axis-aligned unit direction t = -(offset - 0.5) / 1, the same rounding as 0.5 - offset
        np.testing.assert_array_equal(hit.normal, np.append(normal, 0.0))
        assert hit.t == pytest.approx(0.5 - section.offsets[k], abs=1e-15)


@pytest.mark.parametrize("k", [0, 1, 2])
def test_ray_against_a_prism_face_hits_it_with_its_face_index(k):
    prism = objects.get("prism_s50_h120")
    normal = prism.cross_section(0.05).normals[k]
    inradius = 0.05 / (2.0 * math.sqrt(3.0))
    along = 0.004 * np.array([-normal[1], normal[0]])
    foot = inradius * normal + along
    hit = prism.ray_intersection(np.append(foot + 0.1 * normal, 0.05), np.append(-normal, 0.0))
    assert hit.face == f"side_{k}"
    assert hit.t == pytest.approx(0.1, abs=ROUNDING_M)  # m: sqrt(3), BLAS norm and dot
    np.testing.assert_allclose(hit.point, np.append(foot, 0.05), rtol=0.0, atol=ROUNDING_M)
    # exact up to 1e-15: the hit's normal is the section's normal copied
    np.testing.assert_allclose(hit.normal, np.append(normal, 0.0), rtol=0.0, atol=1e-15)


def test_ray_along_plus_x_hits_the_prisms_back_face_side_1():
    prism = objects.get("prism_s50_h120")
    hit = prism.ray_intersection([-0.2, 0.003, 0.05], [1.0, 0.0, 0.0])
    back = -0.05 / (2.0 * math.sqrt(3.0))
    assert hit.face == "side_1"
    # the code's offset is 0.5 * (0.05 / sqrt(3)), not 0.05 / (2 sqrt(3)): rounds differently
    np.testing.assert_allclose(hit.point, [back, 0.003, 0.05], rtol=0.0, atol=ROUNDING_M)
    np.testing.assert_array_equal(hit.normal, [-1.0, 0.0, 0.0])  # exact: the section's (-1, 0)


def test_an_exact_edge_hit_is_labelled_by_the_side_face():
    cuboid = objects.get("cuboid_40x60x200")
    hit = cuboid.ray_intersection([0.12, 0.0, 0.3], [-1.0, 0.0, -1.0])
    assert hit.face == "side_0"
    np.testing.assert_array_equal(hit.normal, [1.0, 0.0, 0.0])  # exact: the section's (1, 0)
    np.testing.assert_allclose(hit.point, [0.02, 0.0, 0.2], rtol=0.0, atol=ROUNDING_M)


def test_ray_at_a_pose_hits_the_world_top_of_a_lying_cylinder():
    # Cylinder turned +90 deg about x: its axis runs along -y of World from (0.3, -0.1, 0.05).
    cylinder = objects.get("cylinder_d40_h200")
    X_WO = RigidTransform(RotationMatrix.MakeXRotation(0.5 * math.pi), [0.3, -0.1, 0.05])
    hit = ray_intersection_world(cylinder, X_WO, [0.3, -0.2, 1.0], [0.0, 0.0, -3.0])
    assert hit.face == "side"
    # through Drake's transforms with cos(pi/2) ~ 6e-17: rounding, not exact
    assert hit.t == pytest.approx(0.93, abs=ROUNDING_M)
    np.testing.assert_allclose(hit.point, [0.3, -0.2, 0.07], rtol=0.0, atol=ROUNDING_M)
    np.testing.assert_allclose(hit.normal, [0.0, 0.0, 1.0], rtol=0.0, atol=ROUNDING_M)


def test_direction_length_does_not_change_the_hit():
    frustum = objects.get("frustum_d60_d30_h100")
    origin, direction = np.array([0.2, 0.05, 0.03]), np.array([-1.0, -0.2, 0.1])
    reference = frustum.ray_intersection(origin, direction)
    for scale in (1e-200, 1e-3, 1e200):
        hit = frustum.ray_intersection(origin, scale * direction)
        # scale * direction, normalised, need not round to the same unit vector: up to rounding
        assert hit.t == pytest.approx(reference.t, abs=ROUNDING_M) and hit.face == reference.face
        np.testing.assert_allclose(hit.point, reference.point, rtol=0.0, atol=ROUNDING_M)


def test_hit_arrays_are_read_only():
    hit = objects.get("sphere_d72").ray_intersection([0.0, 0.0, 1.0], [0.0, 0.0, -1.0])
    with pytest.raises(ValueError):
        hit.point[0] = 1.0
    with pytest.raises(ValueError):
        hit.normal[0] = 1.0


# --- misses and touches ---------------------------------------------------------------------------


@pytest.mark.parametrize("clearance", [1e-10, 1e-6, 1e-3])
def test_rays_passing_beside_each_shape_by_a_clearance_miss(clearance):
    sphere = objects.get("sphere_d72")
    r = sphere.radius
    assert sphere.ray_intersection([-0.2, r + clearance, r], [1.0, 0.0, 0.0]) is None
    cylinder = objects.get("cylinder_d40_h200")
    assert cylinder.ray_intersection([0.5, 0.02 + clearance, 0.1], [-1.0, 0.0, 0.0]) is None
    assert cylinder.ray_intersection([0.5, 0.0, 0.2 + clearance], [-1.0, 0.0, 0.0]) is None
    assert cylinder.ray_intersection([0.5, 0.0, -clearance], [-1.0, 0.0, 0.0]) is None
    cone = objects.get("cone_d60_h100")
    radius_at_z = 0.03 * (1.0 - 0.04 / 0.1)
    assert cone.ray_intersection([0.2, radius_at_z + clearance, 0.04], [-1.0, 0.0, 0.0]) is None
    assert cone.ray_intersection([0.2, 0.0, 0.1 + clearance], [-1.0, 0.0, 0.0]) is None
    cup = objects.get("frustum_d40_d70_h90")
    assert cup.ray_intersection([0.035 + clearance, 0.0, 0.5], [0.0, 0.0, -1.0]) is None
    cuboid = objects.get("cuboid_40x60x200")
    assert cuboid.ray_intersection([0.5, 0.03 + clearance, 0.1], [-1.0, 0.0, 0.0]) is None
    assert cuboid.ray_intersection([0.5, 0.0, 0.2 + clearance], [-1.0, 0.0, 0.0]) is None
    prism = objects.get("prism_s50_h120")
    normal = prism.cross_section(0.0).normals[0]
    inradius = 0.05 / (2.0 * math.sqrt(3.0))
    along = np.array([-normal[1], normal[0]])
    start = (inradius + clearance) * normal - 0.2 * along
    assert prism.ray_intersection(np.append(start, 0.06), np.append(along, 0.0)) is None


def test_a_ray_exactly_tangent_to_a_sphere_touches_it_at_the_tangent_point():
    sphere = objects.get("sphere_d72")
    r = sphere.radius
    hit = sphere.ray_intersection([-0.2, r, r], [1.0, 0.0, 0.0])
    assert hit.face == "side" and hit.t == pytest.approx(0.2, abs=1e-12)
    np.testing.assert_allclose(hit.point, [0.0, r, r], rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(hit.normal, [0.0, 1.0, 0.0], rtol=0.0, atol=1e-9)


def test_a_ray_lying_in_a_cuboids_top_plane_touches_it_at_the_edge():
    cuboid = objects.get("cuboid_40x60x200")
    hit = cuboid.ray_intersection([0.5, 0.01, 0.2], [-1.0, 0.0, 0.0])
    # exact up to 1e-15: t = -(0.02 - 0.5) / 1, one correctly rounded subtraction
    assert hit.face == "side_0" and hit.t == pytest.approx(0.48, abs=1e-15)


@pytest.mark.parametrize("name", ONE_PER_KIND)
def test_rays_pointing_away_from_each_shape_miss(name):
    obj = objects.get(name)
    rng = np.random.default_rng(7)
    for _ in range(50):
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        origin = obj.p_OCm + 2.0 * obj.max_distance_from_com * u
        assert obj.ray_intersection(origin, u + rng.uniform(-0.3, 0.3, size=3)) is None
        assert obj.ray_intersection(origin, -u) is not None


# --- rays from inside -----------------------------------------------------------------------------


@pytest.mark.parametrize("name", ONE_PER_KIND)
def test_rays_from_inside_return_the_exit_point_flagged_from_inside(name):
    obj = objects.get(name)
    rng = np.random.default_rng(11)
    for _ in range(40):
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        origin = obj.p_OCm + rng.uniform(-0.3, 0.3, size=3) * obj.max_distance_from_com * 0.3
        assert obj.signed_distance(origin) < 0.0
        hit = obj.ray_intersection(origin, u)
        assert hit.from_inside and hit.t > 0.0
        assert abs(obj.signed_distance(hit.point)) <= 1e-12
        before = origin + np.outer(np.linspace(0.0, hit.t, 200, endpoint=False), u)
        assert np.all(obj.signed_distance(before) < 0.0)
        entry = obj.ray_intersection(hit.point + 0.1 * u, -u)
        assert not entry.from_inside and entry.face == hit.face
        assert entry.t == pytest.approx(0.1, abs=1e-12)
        np.testing.assert_allclose(entry.normal, hit.normal, rtol=0.0, atol=1e-9)


def test_ray_from_a_cylinders_centre_exits_through_its_side_with_the_outward_normal():
    cylinder = objects.get("cylinder_d40_h200")
    hit = cylinder.ray_intersection([0.0, 0.0, 0.1], [0.0, -1.0, 0.0])
    assert hit.from_inside and hit.face == "side"
    assert hit.t == pytest.approx(0.02, abs=ROUNDING_M)  # m: a root of the quadratic (sqrt)
    # exact up to 1e-15: on the y axis hypot(0, y) = |y|, so the normal is -h/h = -1 and 0
    np.testing.assert_allclose(hit.normal, [0.0, -1.0, 0.0], rtol=0.0, atol=1e-15)


def test_ray_from_a_cuboids_centre_up_exits_through_its_top():
    cuboid = objects.get("cuboid_40x60x200")
    hit = cuboid.ray_intersection([0.0, 0.0, 0.1], [0.0, 0.0, 1.0])
    assert hit.from_inside and hit.face == "top"
    # exact: t = (0.2 - 0.1) / 1 and 0.2 - 0.1 == 0.1 in binary; the code assigns the normal
    assert hit.t == pytest.approx(0.1, abs=1e-15)
    np.testing.assert_array_equal(hit.normal, [0.0, 0.0, 1.0])


def test_a_ray_starting_on_the_surface_hits_at_t_zero_either_way():
    cuboid = objects.get("cuboid_40x60x200")
    outward = cuboid.ray_intersection([0.02, 0.0, 0.1], [1.0, 0.0, 0.0])
    inward = cuboid.ray_intersection([0.02, 0.0, 0.1], [-1.0, 0.0, 0.0])
    for hit in (outward, inward):
        # exact: the code snaps t to 0.0 on the surface, so the point is the origin itself
        assert hit.t == 0.0 and hit.face == "side_0"
        np.testing.assert_array_equal(hit.point, [0.02, 0.0, 0.1])
    assert outward.from_inside and not inward.from_inside


def test_a_ray_starting_on_a_cylinders_side_hits_at_t_zero_either_way():
    cylinder = objects.get("cylinder_d40_h200")
    outward = cylinder.ray_intersection([0.0, 0.02, 0.1], [0.0, 1.0, 0.3])
    inward = cylinder.ray_intersection([0.0, 0.02, 0.1], [0.0, -1.0, 0.3])
    for hit in (outward, inward):
        # exact: t snapped to 0.0, the point is the origin, and hypot(0, y) = |y| gives (0, 1, 0)
        assert hit.t == 0.0 and hit.face == "side"
        np.testing.assert_allclose(hit.normal, [0.0, 1.0, 0.0], rtol=0.0, atol=1e-15)
    assert outward.from_inside and not inward.from_inside


# --- bad input ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "direction",
    [[0.0, 0.0, 0.0], [math.nan, 0.0, 1.0], [math.inf, 0.0, 0.0], [1.0, 0.0], "x", None],
)
def test_a_zero_or_non_finite_direction_is_rejected_naming_direction(direction):
    cylinder = objects.get("cylinder_d40_h200")
    with pytest.raises(ValueError, match="direction_O"):
        cylinder.ray_intersection([0.5, 0.0, 0.1], direction)
    with pytest.raises(ValueError, match="direction_W"):
        ray_intersection_world(cylinder, RigidTransform(), [0.5, 0.0, 0.1], direction)


@pytest.mark.parametrize("origin", [[math.nan, 0.0, 0.1], [0.5, -math.inf, 0.1], [0.5, 0.1], "o"])
def test_a_non_finite_origin_is_rejected_naming_origin(origin):
    prism = objects.get("prism_s50_h120")
    with pytest.raises(ValueError, match="origin_O"):
        prism.ray_intersection(origin, [-1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="origin_W"):
        ray_intersection_world(prism, RigidTransform(), origin, [-1.0, 0.0, 0.0])
