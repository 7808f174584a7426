"""Tests of the analytic geometry: signed distances, closest points and normals, cross-sections."""

import math

import numpy as np
import pytest
from object_samples import CATALOG, ROTATING_KINDS, ROUNDING_M, cloud

from adagrasp_drake import objects
from adagrasp_drake.objects import Circle, Polygon


# --- signed distance and closest points -----------------------------------------------------------


def test_signed_distance_at_hand_computed_points():
    # m: hand-computed distances against norms, BLAS products and square roots, up to rounding;
    # the sphere's centre and bottom point are exact (0 - r, and sqrt(r*r) = r), kept at 1e-15
    sphere = objects.get("sphere_d72")
    assert sphere.signed_distance([0.0, 0.0, 0.036]) == pytest.approx(-0.036, abs=1e-15)
    assert sphere.signed_distance([0.0, 0.0, 0.0]) == pytest.approx(0.0, abs=1e-15)
    assert sphere.signed_distance([0.03, 0.04, 0.036]) == pytest.approx(0.014, abs=ROUNDING_M)

    cylinder = objects.get("cylinder_d40_h200")
    assert cylinder.signed_distance([0.03, 0.0, 0.1]) == pytest.approx(0.01, abs=ROUNDING_M)
    assert cylinder.signed_distance([0.0, 0.0, 0.1]) == pytest.approx(-0.02, abs=ROUNDING_M)
    assert cylinder.signed_distance([0.0, 0.0, 0.195]) == pytest.approx(-0.005, abs=ROUNDING_M)
    assert cylinder.signed_distance([0.0, 0.03, 0.21]) == pytest.approx(
        math.sqrt(2e-4), abs=ROUNDING_M
    )
    assert cylinder.signed_distance([0.01, 0.0, -0.004]) == pytest.approx(0.004, abs=ROUNDING_M)

    cone = objects.get("cone_d60_h100")
    slant = math.hypot(0.1, 0.03)
    # Above the apex.
    assert cone.signed_distance([0.0, 0.0, 0.11]) == pytest.approx(0.01, abs=ROUNDING_M)
    # On the axis at z = 0.05 the side is nearer than the bottom: distance (0.1 - z) * 0.03 / slant.
    assert cone.signed_distance([0.0, 0.0, 0.05]) == pytest.approx(
        -0.05 * 0.03 / slant, abs=ROUNDING_M
    )
    # Beyond the bottom rim, below the side's normal cone: distance to the rim circle.
    assert cone.signed_distance([0.0, 0.035, -0.012]) == pytest.approx(0.013, abs=ROUNDING_M)

    frustum = objects.get("frustum_d60_d30_h100")
    # Outward along the side normal from the mid-height rim point (r = 0.0225).
    n = np.array([0.1, 0.015]) / math.hypot(0.1, 0.015)
    r, z = np.array([0.0225, 0.05]) + 0.007 * n
    assert frustum.signed_distance([0.0, -r, z]) == pytest.approx(0.007, abs=ROUNDING_M)
    assert frustum.signed_distance([0.0, 0.0, 0.099]) == pytest.approx(-0.001, abs=ROUNDING_M)

    cuboid = objects.get("cuboid_40x60x200")
    assert cuboid.signed_distance([0.0, 0.0, 0.1]) == pytest.approx(-0.02, abs=ROUNDING_M)
    assert cuboid.signed_distance([0.023, 0.034, 0.2]) == pytest.approx(0.005, abs=ROUNDING_M)
    assert cuboid.signed_distance([0.023, 0.034, 0.212]) == pytest.approx(0.013, abs=ROUNDING_M)
    assert cuboid.signed_distance([0.0, -0.029, 0.15]) == pytest.approx(-0.001, abs=ROUNDING_M)

    prism = objects.get("prism_s50_h120")
    inradius = 0.05 / (2.0 * math.sqrt(3.0))
    assert prism.signed_distance([0.0, 0.0, 0.06]) == pytest.approx(-inradius, abs=ROUNDING_M)
    # Straight out from the vertex on +x, inside that vertex's normal cone: distance to the vertex.
    vertex_x = 0.05 / math.sqrt(3.0)
    assert prism.signed_distance([vertex_x + 0.01, 0.0, 0.06]) == pytest.approx(
        0.01, abs=ROUNDING_M
    )
    assert prism.signed_distance([-inradius - 0.004, 0.01, 0.06]) == pytest.approx(
        0.004, abs=ROUNDING_M
    )
    assert prism.signed_distance([-inradius - 0.003, 0.0, -0.004]) == pytest.approx(
        0.005, abs=ROUNDING_M
    )


@pytest.mark.parametrize("obj", CATALOG, ids=lambda obj: obj.name)
def test_signed_distance_is_negative_at_the_com_and_positive_beyond_the_bounding_sphere(obj):
    assert obj.signed_distance(obj.p_OCm) < 0.0
    rng = np.random.default_rng(2)
    directions = rng.normal(size=(200, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    far = obj.p_OCm + (obj.max_distance_from_com + 0.001) * directions
    assert np.all(obj.signed_distance(far) >= 0.001 - 1e-12)


@pytest.mark.parametrize("obj", CATALOG, ids=lambda obj: obj.name)
def test_closest_surface_points_agree_with_the_signed_distance(obj):
    points = cloud(obj, 3000, seed=17)
    sd = obj.signed_distance(points)
    closest, normals = obj.closest_surface_point(points)
    assert np.any(sd < 0.0) and np.any(sd > 0.0)
    np.testing.assert_allclose(np.linalg.norm(points - closest, axis=1), np.abs(sd), atol=1e-12)
    np.testing.assert_allclose(obj.signed_distance(closest), 0.0, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(closest + sd[:, np.newaxis] * normals, points, atol=1e-12)
    # The normal points out: a step along it leaves the body, a step against it enters.
    assert np.all(obj.signed_distance(closest + 1e-4 * normals) > 0.0)


def test_closest_surface_point_takes_one_point_and_gives_edge_and_face_normals():
    cuboid = objects.get("cuboid_40x60x200")
    point, normal = cuboid.closest_surface_point([0.03, 0.04, 0.21])
    assert point.shape == (3,) and isinstance(cuboid.signed_distance([0.0, 0.0, 0.0]), float)
    np.testing.assert_allclose(point, [0.02, 0.03, 0.2], atol=1e-15)
    np.testing.assert_allclose(normal, np.ones(3) / math.sqrt(3.0), atol=1e-15)
    point, normal = cuboid.closest_surface_point([0.02, 0.0, 0.1])  # exactly on the +x face
    np.testing.assert_allclose(point, [0.02, 0.0, 0.1], atol=1e-15)
    np.testing.assert_allclose(normal, [1.0, 0.0, 0.0])
    point, normal = cuboid.closest_surface_point([0.0, -0.025, 0.1])  # inside, nearest the -y face
    np.testing.assert_allclose(point, [0.0, -0.03, 0.1], atol=1e-15)
    np.testing.assert_allclose(normal, [0.0, -1.0, 0.0])
    cone = objects.get("cone_d60_h100")
    point, normal = cone.closest_surface_point([0.0, 0.0, 0.13])  # above the apex
    np.testing.assert_allclose(point, [0.0, 0.0, 0.1], atol=1e-15)
    np.testing.assert_allclose(normal, [0.0, 0.0, 1.0], atol=1e-15)
    sphere = objects.get("sphere_d72")
    point, normal = sphere.closest_surface_point([0.0, 0.0, 0.036])  # the centre: +z by convention
    np.testing.assert_allclose(point, [0.0, 0.0, 0.072])
    np.testing.assert_allclose(normal, [0.0, 0.0, 1.0])
    with pytest.raises(ValueError, match=r"p_O must have shape \(3,\) or \(N, 3\)"):
        sphere.signed_distance([0.0, 0.0])


# --- cross-sections -------------------------------------------------------------------------------


def test_rotating_cross_sections_are_circles_of_the_known_radius():
    sphere = objects.get("sphere_d72")
    assert sphere.cross_section(0.0) == Circle(0.0)  # exact: r**2 - (-r)**2 is 0
    section = sphere.cross_section(0.036)
    assert isinstance(section, Circle)
    assert section.radius == pytest.approx(0.036, abs=ROUNDING_M)  # m: sqrt of libm's r**2
    assert sphere.cross_section(0.018).radius == pytest.approx(
        0.036 * math.sqrt(3.0) / 2.0, abs=ROUNDING_M)
    assert sphere.cross_section(0.072).radius == pytest.approx(0.0, abs=1e-9)
    assert objects.get("cylinder_d40_h200").cross_section(0.13) == Circle(0.02)  # exact: a copy
    frustum = objects.get("frustum_d60_d30_h100")
    for z, radius in ((0.0, 0.03), (0.05, 0.0225), (0.08, 0.018), (0.1, 0.015)):
        assert frustum.cross_section(z).radius == pytest.approx(radius, abs=ROUNDING_M)
    # exact up to 1e-15: a + (0 - a) * h / h is 0 (-a * h / h rounds back to -a)
    assert objects.get("cone_d60_h100").cross_section(0.1).radius == pytest.approx(0.0, abs=1e-15)
    cup = objects.get("frustum_d40_d70_h90")
    assert cup.cross_section(0.045).radius == pytest.approx(0.0275, abs=ROUNDING_M)


@pytest.mark.parametrize("name", ROTATING_KINDS)
def test_circle_sections_lie_on_the_surface(name):
    obj = objects.get(name)
    for z in np.linspace(0.001, obj.height - 0.001, 9):
        radius = obj.cross_section(z).radius
        angles = np.linspace(0.0, 2.0 * math.pi, 7)
        ring = np.column_stack([radius * np.cos(angles), radius * np.sin(angles), np.full(7, z)])
        # m: on the surface up to rounding (NumPy's cos/sin are CPU-dispatched)
        np.testing.assert_allclose(obj.signed_distance(ring), 0.0, rtol=0.0, atol=ROUNDING_M)


def test_polygon_sections_have_ccw_vertices_on_their_outward_unit_faces():
    cuboid = objects.get("cuboid_40x60x200").cross_section(0.1)
    assert isinstance(cuboid, Polygon)
    np.testing.assert_allclose(
        cuboid.vertices, [[0.02, -0.03], [0.02, 0.03], [-0.02, 0.03], [-0.02, -0.03]]
    )
    np.testing.assert_allclose(cuboid.normals, [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    np.testing.assert_allclose(cuboid.offsets, [0.02, 0.03, 0.02, 0.03])
    prism = objects.get("prism_s50_h120").cross_section(0.0)
    np.testing.assert_allclose(prism.vertices[0], [0.05 / math.sqrt(3.0), 0.0])
    np.testing.assert_allclose(prism.offsets, [0.05 / (2.0 * math.sqrt(3.0))] * 3)
    for obj in CATALOG:
        if obj.rotating:
            continue
        for z in (0.0, 0.5 * obj.height, obj.height):
            polygon = obj.cross_section(z)
            v, n, w = polygon.vertices, polygon.normals, polygon.offsets
            following = np.roll(v, -1, axis=0)
            signed_area = 0.5 * np.sum(v[:, 0] * following[:, 1] - following[:, 0] * v[:, 1])
            # Counter-clockwise, with the right area.
            assert signed_area == pytest.approx(obj.volume / obj.height, rel=1e-12)
            np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-15)
            np.testing.assert_allclose(np.sum(n * v, axis=1), w, atol=1e-15)
            np.testing.assert_allclose(np.sum(n * following, axis=1), w, atol=1e-15)
            assert np.all(n @ v.mean(axis=0) < w)  # outward: the centroid is inside every face
    with pytest.raises(ValueError, match=r"Polygon needs vertices \(K, 2\)"):
        Polygon(vertices=[[0.0, 0.0]], normals=[[1.0, 0.0], [0.0, 1.0]], offsets=[0.0])


def test_cross_section_rejects_heights_outside_the_object():
    cylinder = objects.get("cylinder_d40_h200")
    for z in (-0.001, 0.2001, float("nan")):
        with pytest.raises(ValueError, match=r"z must be in \[0, 0.2\] m"):
            cylinder.cross_section(z)
