"""Tests of the object database: catalog, analytic geometry, model files, friction combination."""

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from scipy import integrate
from scipy.stats import qmc

from adagrasp_drake import objects, paths

from adagrasp_drake.objects import materials, shapes
from adagrasp_drake.objects import Circle, Cuboid, Cylinder, Frustum, Polygon, Prism, Sphere

CATALOG = objects.catalog()
PAPER_OBJECTS = (
    "sphere_d72",
    "cylinder_d40_h200",
    "frustum_d60_d30_h100",
    "cone_d60_h100",
    "cuboid_40x60x200",
    "block_31x62x100",
    "prism_s50_h120",
)
ONE_PER_KIND = (
    "sphere_d72",
    "cylinder_d40_h200",
    "frustum_d60_d30_h100",
    "frustum_d40_d70_h90",
    "cone_d60_h100",
    "cuboid_40x60x200",
    "prism_s50_h120",
)
ROTATING_KINDS = [name for name in ONE_PER_KIND if objects.get(name).rotating]
MESHED = [obj for obj in CATALOG if obj.mesh_obj() is not None]
ROUNDING_M = 1e-12
"""Tolerance (m) on a distance or point computed in floating point against a hand-computed one:
far above rounding (~1e-17 m on these ~0.1 m objects, times a few operations of norms, BLAS
matrix products, square roots and NumPy's CPU-dispatched trigonometry), far below any geometric
error a test looks for."""


def _cloud(obj, n, seed):
    """Points in a box 1.5 times the object's extent around it (both inside and outside)."""
    rho = obj.max_distance_from_com
    rng = np.random.default_rng(seed)
    return obj.p_OCm + rng.uniform(-1.5 * rho, 1.5 * rho, size=(n, 3))


def _parse_obj(text):
    vertices, faces = [], []
    for line in text.splitlines():
        if line.startswith("v "):
            vertices.append([float(v) for v in line.split()[1:]])
        elif line.startswith("f "):
            faces.append([int(i) - 1 for i in line.split()[1:]])
    return np.array(vertices), np.array(faces)


# --- catalog ---------------------------------------------------------------------------------------


def test_catalog_has_30_unique_names_six_per_shape_in_a_fixed_order():
    names = [obj.name for obj in CATALOG]
    assert len(names) == 30
    assert len(set(names)) == 30
    for shape in ("sphere", "cylinder", "frustum", "cuboid", "prism"):
        assert sum(obj.shape == shape for obj in CATALOG) == 6
    assert [obj.name for obj in objects.catalog()] == names
    assert names[0] == "sphere_d40" and names[-1] == "prism_s80_h50"


def test_catalog_holds_the_papers_objects_with_their_sizes():
    # exact: each size is whole mm / 1000 (or / 2000), one correctly rounded division whose
    # result is the double nearest the decimal literal
    for name in PAPER_OBJECTS:
        assert objects.get(name) in CATALOG
    assert objects.get("sphere_d72").radius == 0.036
    cylinder = objects.get("cylinder_d40_h200")
    assert (cylinder.radius, cylinder.height) == (0.02, 0.2)
    cuboid = objects.get("cuboid_40x60x200")
    assert (cuboid.size_x, cuboid.size_y, cuboid.height) == (0.04, 0.06, 0.2)
    block = objects.get("block_31x62x100")
    assert isinstance(block, Cuboid)
    assert (block.size_x, block.size_y, block.height) == (0.031, 0.062, 0.1)
    frustum = objects.get("frustum_d60_d30_h100")
    assert (frustum.bottom_radius, frustum.top_radius, frustum.height) == (0.03, 0.015, 0.1)
    cone = objects.get("cone_d60_h100")
    assert (cone.shape, cone.bottom_radius, cone.top_radius, cone.height) == ("frustum", 0.03, 0.0, 0.1)
    prism = objects.get("prism_s50_h120")
    assert (prism.side, prism.height) == (0.05, 0.12)


def test_catalog_materials_are_wood_or_plastic_with_rubber_fingertips_and_a_slippery_block():
    for obj in CATALOG:
        assert 400.0 <= obj.density <= 1200.0
        assert obj.friction_fingertip == 1.0
        assert obj.friction_table == (0.3 if obj.name == "block_31x62x100" else 0.5)
    block = objects.get("block_31x62x100")
    assert block.mass == pytest.approx(700.0 * 0.031 * 0.062 * 0.1, rel=1e-12)
    # Tipping the block over its long bottom edge with a push at its top takes m g (0.062/2)/0.1.
    assert block.mass * 9.81 * 0.031 / 0.1 == pytest.approx(0.409, abs=1e-3)


def test_catalog_objects_fit_a_human_sized_hand():
    for obj in CATALOG:
        # exact: heights are whole mm / 1000 or 2 * (whole mm / 2000); sphere_d40 and the
        # 200 mm objects sit on the bounds
        assert 0.040 <= obj.height <= 0.200
        if obj.shape in ("sphere", "cylinder", "frustum"):
            section = max(obj.cross_section(z).radius for z in np.linspace(0.0, obj.height, 21))
            width = 2.0 * section
        else:
            polygon = obj.cross_section(0.0)
            extent = polygon.vertices.max(axis=0) - polygon.vertices.min(axis=0)
            width = extent.min()
        # m: cylinder_d30 and cuboid_30x45 sit on the lower bound, sphere_d90 (via sqrt(r**2 -
        # (z - r)**2), libm pow) on the upper one: up to rounding
        assert 0.030 - ROUNDING_M <= width <= 0.090 + ROUNDING_M, obj.name


def test_readme_lists_every_catalog_object():
    readme = (paths.models_dir() / "objects" / "README.md").read_text(encoding="utf-8")
    for obj in CATALOG:
        assert f"`{obj.name}`" in readme


# --- mass properties --------------------------------------------------------------------------------


def _revolved_mass_properties(radius_at, height, density):
    """Mass, COM height and (I_xx, I_zz) about Cm of a solid of revolution, by nested quadrature."""
    opts = dict(epsabs=0.0, epsrel=1e-12)

    def integral(f):
        ring = lambda r, z: 2.0 * math.pi * r * f(r, z)  # noqa: E731
        return integrate.dblquad(ring, 0.0, height, 0.0, radius_at, **opts)[0]

    mass = density * integral(lambda r, z: 1.0)
    zc = density * integral(lambda r, z: z) / mass
    izz = density * integral(lambda r, z: r * r)
    ixx = density * integral(lambda r, z: 0.5 * r * r + (z - zc) ** 2)
    return mass, zc, ixx, izz


@pytest.mark.parametrize("name", ROTATING_KINDS)
def test_rotating_mass_properties_match_quadrature_over_rings(name):
    obj = objects.get(name)
    if obj.shape == "sphere":
        radius = obj.radius
        radius_at = lambda z: math.sqrt(max(0.0, radius**2 - (z - radius) ** 2))  # noqa: E731
    elif obj.shape == "cylinder":
        radius_at = lambda z: obj.radius  # noqa: E731
    else:
        a, b, h = obj.bottom_radius, obj.top_radius, obj.height
        radius_at = lambda z: a + (b - a) * z / h  # noqa: E731
    mass, zc, ixx, izz = _revolved_mass_properties(radius_at, obj.height, obj.density)
    assert obj.mass == pytest.approx(mass, rel=1e-8)
    np.testing.assert_allclose(obj.p_OCm, [0.0, 0.0, zc], rtol=0.0, atol=1e-10)
    np.testing.assert_allclose(obj.I_Cm, np.diag([ixx, ixx, izz]), rtol=1e-7, atol=0.0)


def test_prism_mass_properties_match_triple_quadrature():
    prism = objects.get("prism_s50_h120")
    s, h, rho = prism.side, prism.height, prism.density
    rc = s / math.sqrt(3.0)

    def integral(f):
        """rho times the integral of f(p) over the prism: x across the triangle, y between its sides."""
        half_width = lambda x: (rc - x) / math.sqrt(3.0)  # noqa: E731
        integrand = lambda z, y, x: f(np.array([x, y, z]))  # noqa: E731
        lower = lambda x: -half_width(x)  # noqa: E731
        opts = dict(epsabs=1e-16, epsrel=1e-11)
        return rho * integrate.tplquad(integrand, -0.5 * rc, rc, lower, half_width, 0.0, h, **opts)[0]

    mass = integral(lambda p: 1.0)
    com = np.array([integral(lambda p, i=i: p[i]) for i in range(3)]) / mass

    def inertia_element(i, j):
        return integral(lambda p: np.dot(p - com, p - com) * (i == j) - (p - com)[i] * (p - com)[j])

    inertia = np.array([[inertia_element(i, j) for j in range(3)] for i in range(3)])
    assert prism.mass == pytest.approx(mass, rel=1e-9)
    assert prism.mass == pytest.approx(700.0 * math.sqrt(3.0) / 4.0 * 0.05**2 * 0.12, rel=1e-12)
    np.testing.assert_allclose(prism.p_OCm, com, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(prism.I_Cm, inertia, rtol=0.0, atol=1e-9 * np.abs(inertia).max())


@pytest.mark.parametrize("name", ONE_PER_KIND)
def test_mass_properties_match_quasi_monte_carlo_over_the_signed_distance(name):
    # Integrates the indicator "signed_distance <= 0" with 2^16 scrambled Sobol points (fixed seed)
    # over the tight bounding box: checks the formulas and the inside test against each other.
    obj = objects.get(name)
    surface, _ = obj.closest_surface_point(_cloud(obj, 4000, seed=3))
    lo, hi = surface.min(axis=0), surface.max(axis=0)
    points = lo + qmc.Sobol(3, scramble=True, seed=7).random_base2(16) * (hi - lo)
    inside = points[obj.signed_distance(points) <= 0.0]
    mass = obj.density * np.prod(hi - lo) * len(inside) / len(points)
    com = inside.mean(axis=0)
    d = inside - com
    inertia = obj.mass * (np.eye(3) * np.sum(d * d) - d.T @ d) / len(inside)
    assert obj.mass == pytest.approx(mass, rel=3e-3)
    np.testing.assert_allclose(obj.p_OCm, com, rtol=0.0, atol=1e-4)
    np.testing.assert_allclose(obj.I_Cm, inertia, rtol=0.0, atol=3e-3 * np.abs(obj.I_Cm).max())


def test_simple_shapes_have_the_textbook_mass_properties():
    sphere = objects.get("sphere_d72")
    assert sphere.mass == pytest.approx(1050.0 * 4.0 / 3.0 * math.pi * 0.036**3, rel=1e-12)
    np.testing.assert_allclose(sphere.I_Cm, np.eye(3) * 0.4 * sphere.mass * 0.036**2, rtol=1e-12)
    cuboid = objects.get("cuboid_40x60x200")
    m = 700.0 * 0.04 * 0.06 * 0.2
    assert cuboid.mass == pytest.approx(m, rel=1e-12)
    np.testing.assert_allclose(cuboid.p_OCm, [0.0, 0.0, 0.1])
    expected = np.diag([0.06**2 + 0.2**2, 0.04**2 + 0.2**2, 0.04**2 + 0.06**2]) * m / 12.0
    np.testing.assert_allclose(cuboid.I_Cm, expected, rtol=1e-12)
    cone = objects.get("cone_d60_h100")
    np.testing.assert_allclose(cone.p_OCm, [0.0, 0.0, 0.025], atol=1e-15)
    np.testing.assert_allclose(
        cone.I_Cm.diagonal(),
        [0.15 * cone.mass * 0.03**2 + 0.0375 * cone.mass * 0.1**2] * 2 + [0.3 * cone.mass * 0.03**2],
        rtol=1e-12,
    )


@pytest.mark.parametrize("obj", CATALOG, ids=lambda obj: obj.name)
def test_max_distance_from_com_bounds_and_is_attained_by_surface_points(obj):
    surface, _ = obj.closest_surface_point(_cloud(obj, 20000, seed=11))
    distances = np.linalg.norm(surface - obj.p_OCm, axis=1)
    assert distances.max() <= obj.max_distance_from_com + 1e-12
    assert distances.max() >= obj.max_distance_from_com - 1e-6


# --- symmetry ---------------------------------------------------------------------------------------


def test_symmetry_periods_and_largest_yaw_errors():
    for name in ("sphere_d72", "cylinder_d40_h200", "cone_d60_h100", "frustum_d60_d30_h100"):
        obj = objects.get(name)
        assert obj.rotating and obj.symmetry_period is None and obj.max_dtheta == 0.0
    assert objects.get("cuboid_40x60x200").symmetry_period == pytest.approx(math.pi)
    assert objects.get("cuboid_40x60x200").max_dtheta == pytest.approx(math.pi / 2.0)
    assert objects.get("cuboid_50x50x100").symmetry_period == pytest.approx(math.pi / 2.0)
    assert objects.get("cuboid_50x50x100").max_dtheta == pytest.approx(math.pi / 4.0)
    assert objects.get("prism_s50_h120").symmetry_period == pytest.approx(2.0 * math.pi / 3.0)
    assert objects.get("prism_s50_h120").max_dtheta == pytest.approx(math.pi / 3.0)
    assert not objects.get("prism_s50_h120").rotating and not objects.get("block_31x62x100").rotating


def test_prism_maps_onto_itself_under_its_symmetry_period():
    prism = objects.get("prism_s50_h120")
    c, s = math.cos(prism.symmetry_period), math.sin(prism.symmetry_period)
    points = _cloud(prism, 500, seed=5)
    rotated = points @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]).T
    # m: the same distances up to rounding of the rotation (BLAS matrix product, libm cos/sin)
    np.testing.assert_allclose(
        prism.signed_distance(rotated), prism.signed_distance(points), rtol=0.0, atol=ROUNDING_M
    )


# --- signed distance and closest points ------------------------------------------------------------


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
    assert cylinder.signed_distance([0.0, 0.03, 0.21]) == pytest.approx(math.sqrt(2e-4), abs=ROUNDING_M)
    assert cylinder.signed_distance([0.01, 0.0, -0.004]) == pytest.approx(0.004, abs=ROUNDING_M)

    cone = objects.get("cone_d60_h100")
    slant = math.hypot(0.1, 0.03)
    assert cone.signed_distance([0.0, 0.0, 0.11]) == pytest.approx(0.01, abs=ROUNDING_M)  # above the apex
    # On the axis at z = 0.05 the side is nearer than the bottom: distance (0.1 - z) * 0.03 / slant.
    assert cone.signed_distance([0.0, 0.0, 0.05]) == pytest.approx(-0.05 * 0.03 / slant, abs=ROUNDING_M)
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
    assert prism.signed_distance([vertex_x + 0.01, 0.0, 0.06]) == pytest.approx(0.01, abs=ROUNDING_M)
    assert prism.signed_distance([-inradius - 0.004, 0.01, 0.06]) == pytest.approx(0.004, abs=ROUNDING_M)
    assert prism.signed_distance([-inradius - 0.003, 0.0, -0.004]) == pytest.approx(0.005, abs=ROUNDING_M)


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
    points = _cloud(obj, 3000, seed=17)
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


# --- cross-sections ---------------------------------------------------------------------------------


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
            assert signed_area == pytest.approx(obj.volume / obj.height, rel=1e-12)  # CCW, right area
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


# --- names, lookup and validation -------------------------------------------------------------------


def test_get_parses_new_names_in_mm_with_shape_defaults():
    # exact: each size is its mm text / 1000 (or / 2000), one correctly rounded division whose
    # result is the double nearest the decimal literal
    sphere = objects.get("sphere_d55")
    assert isinstance(sphere, Sphere) and sphere.radius == 0.0275 and sphere.name == "sphere_d55"
    assert sphere.density == objects.PLASTIC_DENSITY and sphere.friction_table == 0.5
    cylinder = objects.get("cylinder_d35.5_h150")
    assert isinstance(cylinder, Cylinder) and (cylinder.radius, cylinder.height) == (0.01775, 0.15)
    frustum = objects.get("frustum_d70_d20_h90")
    assert isinstance(frustum, Frustum)
    assert (frustum.bottom_radius, frustum.top_radius, frustum.height) == (0.035, 0.01, 0.09)
    cone = objects.get("cone_d50_h80")
    assert (cone.bottom_radius, cone.top_radius, cone.height) == (0.025, 0.0, 0.08)
    cuboid = objects.get("cuboid_30x45x91.5")
    assert isinstance(cuboid, Cuboid)
    assert (cuboid.size_x, cuboid.size_y, cuboid.height) == (0.03, 0.045, 0.0915)
    assert cuboid.density == objects.WOOD_DENSITY
    prism = objects.get("prism_s40_h95")
    assert isinstance(prism, Prism) and (prism.side, prism.height) == (0.04, 0.095)
    assert objects.get("sphere_d72") is CATALOG[3]


@pytest.mark.parametrize(
    "name",
    ["torus_d50", "sphere_72", "sphere_d", "cuboid_30x45", "Sphere_d50", "sphere_d-5", "sphere_dnan", ""],
)
def test_get_rejects_unknown_names_listing_the_patterns(name):
    pattern = r"object must be a catalog name or match one of sphere_d<D>, .*prism_s<S>_h<H>"
    with pytest.raises(ValueError, match=pattern):
        objects.get(name)


def test_get_rejects_non_positive_sizes_naming_the_field():
    with pytest.raises(ValueError, match=r"^sphere\.radius must be a finite number > 0 m, got 0\.0$"):
        objects.get("sphere_d0")
    with pytest.raises(ValueError, match=r"cuboid\.size_y must be a finite number > 0 m"):
        objects.get("cuboid_30x0x90")
    with pytest.raises(ValueError, match=r"frustum\.top_radius .*other than bottom_radius"):
        objects.get("frustum_d30_d30_h100")


INVALID = [
    (lambda: Cylinder(radius=-0.01, height=0.1), r"cylinder\.radius must be a finite number > 0 m, got -0\.01"),
    (lambda: Cylinder(0.02, float("nan")), r"cylinder\.height must be a finite number > 0 m, got nan"),
    (lambda: Prism(float("inf"), 0.1), r"prism\.side must be a finite number > 0 m, got inf"),
    (lambda: Sphere("big"), r"sphere\.radius must be a finite number > 0 m, got 'big'"),
    (lambda: Sphere(True), r"sphere\.radius must be a finite number > 0 m, got True"),
    (lambda: Frustum(0.03, -0.001, 0.1), r"frustum\.top_radius must be a finite number >= 0 m, got -0\.001"),
    (lambda: Sphere(0.03, density=0), r"sphere\.density must be a finite number > 0 kg/m\^3, got 0"),
    (
        lambda: Cuboid(0.03, 0.04, 0.05, friction_table=2.0),
        r"cuboid\.friction_table must be a finite number in \(0, 2\), got 2\.0",
    ),
    (
        lambda: Sphere(0.03, friction_fingertip=0.0),
        r"sphere\.friction_fingertip must be a finite number in \(0, 2\), got 0\.0",
    ),
    # Slippery fingertips leave the object geometry a low coefficient; the table's must stay reachable.
    (
        lambda: Sphere(0.03, friction_fingertip=0.2, friction_table=0.5),
        r"sphere\.friction_table must be < 2 \* 0\.111.*, got 0\.5",
    ),
    (lambda: Sphere(0.03, name="a ball"), r"sphere\.name must be a non-empty string.*, got 'a ball'"),
]


@pytest.mark.parametrize("build, message", INVALID)
def test_constructors_reject_invalid_values_naming_field_range_and_value(build, message):
    with pytest.raises(ValueError, match=f"^{message}$"):
        build()


def test_constructors_store_floats_and_derive_canonical_names():
    assert Frustum(0.03, 0.0, 0.1).name == "cone_d60_h100"
    assert Frustum(0.02, 0.035, 0.09).name == "frustum_d40_d70_h90"
    assert Sphere(0.0275).name == "sphere_d55"
    assert Cuboid(0.0315, 0.04, 0.1).name == "cuboid_31.5x40x100"
    cuboid = Cuboid(1, 1, 1, density=500)
    assert isinstance(cuboid.height, float) and isinstance(cuboid.density, float)
    assert cuboid == Cuboid(1.0, 1.0, 1.0, density=500.0)


def test_make_builds_objects_from_sizes_in_metres():
    cylinder = objects.make("cylinder", radius=0.02, height=0.2)
    assert cylinder == objects.get("cylinder_d40_h200")  # exact: 40 / 2000 rounds to 0.02
    cone = objects.make("frustum", bottom_radius=0.0275, top_radius=0.0, height=0.0805)
    assert cone.name == "cone_d55_h80.5"
    assert objects.make("prism", name="wedge", side=0.05, height=0.12).name == "wedge"
    shapes = "sphere, cylinder, frustum, cuboid, prism"
    with pytest.raises(ValueError, match=rf"shape must be one of {shapes}, got 'cone'"):
        objects.make("cone", bottom_radius=0.03, height=0.1)
    with pytest.raises(ValueError, match=r"sphere has no dimension 'diameter'; its dimensions \(m\) are"):
        objects.make("sphere", diameter=0.05)
    with pytest.raises(ValueError, match=r"cylinder dimension 'height' is missing"):
        objects.make("cylinder", radius=0.02)
    with pytest.raises(ValueError, match=r"sphere\.radius must be a finite number > 0 m, got nan"):
        objects.make("sphere", radius=float("nan"))


@pytest.mark.parametrize("obj", CATALOG, ids=lambda obj: obj.name)
def test_canonical_names_round_trip_through_make_and_describe(obj):
    dims = {dim: getattr(obj, dim) for dim in obj.dimension_names()}
    remade = objects.make(obj.shape, **dims)
    if obj.name != "block_31x62x100":
        assert remade == obj
    summary = json.loads(json.dumps(obj.describe()))
    # exact below: the sizes are copied into remade, and describe() holds the same mass property
    # and fields in one process; JSON writes floats with repr, which reads back the same double
    assert summary["name"] == obj.name and summary["shape"] == obj.shape
    expected_mm = {dim: pytest.approx(1000.0 * v, abs=1e-9) for dim, v in dims.items()}
    assert summary["dimensions_mm"] == expected_mm
    assert summary["mass_kg"] == obj.mass and summary["density_kg_m3"] == obj.density
    assert summary["friction_table"] == obj.friction_table
    assert summary["friction_fingertip"] == obj.friction_fingertip


def test_describe_gives_millimetres():
    # exact: describe() rounds the mm to 9 decimals, which gives the whole numbers here
    assert objects.get("sphere_d72").describe()["dimensions_mm"] == {"radius": 36.0}
    block_mm = objects.get("block_31x62x100").describe()["dimensions_mm"]
    assert block_mm == {"size_x": 31.0, "size_y": 62.0, "height": 100.0}


# --- meshes and model files -------------------------------------------------------------------------


@pytest.mark.parametrize("obj", MESHED, ids=lambda obj: obj.name)
def test_convex_meshes_are_watertight_outward_and_on_the_true_surface(obj):
    vertices, faces = _parse_obj(obj.mesh_obj())
    np.testing.assert_allclose(obj.signed_distance(vertices), 0.0, atol=2e-12)
    directed = {(int(f[i]), int(f[(i + 1) % 3])) for f in faces for i in range(3)}
    assert len(directed) == 3 * len(faces)  # no directed edge twice: consistent winding
    assert all((b, a) in directed for a, b in directed)  # every edge shared by two faces: watertight
    assert len(vertices) - len(directed) // 2 + len(faces) == 2  # Euler: a closed sphere-like surface
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    cross = np.cross(b - a, c - a)
    assert np.all(np.linalg.norm(cross, axis=1) > 0.0)
    assert np.all(np.sum(cross * ((a + b + c) / 3.0 - obj.p_OCm), axis=1) > 0.0)  # outward
    volume = np.sum(a * np.cross(b, c)) / 6.0
    if obj.shape == "prism":
        assert volume == pytest.approx(obj.volume, rel=1e-10)
        assert len(vertices) == 6
    else:
        n = objects.FRUSTUM_MESH_SEGMENTS
        assert np.sum(vertices[:, 2] == 0.0) == n + 1  # exact: the code writes z = 0.0 there
        inscribed = n * math.sin(2.0 * math.pi / n) / (2.0 * math.pi)  # area ratio of the n-gon
        assert volume == pytest.approx(inscribed * obj.volume, rel=1e-9)


def test_only_frustums_and_prisms_have_meshes():
    assert {obj.shape for obj in MESHED} == {"frustum", "prism"}
    assert len(MESHED) == 12
    assert objects.get("sphere_d72").mesh_obj() is None


_NUMBER = re.compile(r"[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?")


def _assert_same_model_text(generated, shipped, name):
    """The same text but for the last bits of its numbers.

    The shipped files were written on another machine: their masses and inertias (libm ``pow``)
    and mesh vertices (libm ``cos``/``sin``, then rounded to 1e-12 m) can round differently on
    this CPU. So everything but the numbers must be identical, the SDF numbers equal to 1e-12
    relative and the OBJ vertices to 2e-12 m (a 1e-12 m rounding step either way), far below any
    change of a size, a material or the mesh.
    """
    assert _NUMBER.split(generated) == _NUMBER.split(shipped), name
    a = [float(x) for x in _NUMBER.findall(generated)]
    b = [float(x) for x in _NUMBER.findall(shipped)]
    assert len(a) == len(b), name
    if name.endswith(".obj"):
        np.testing.assert_allclose(a, b, rtol=0.0, atol=2e-12, err_msg=name)
    else:
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=0.0, err_msg=name)


def test_shipped_model_files_are_exactly_the_generated_ones(tmp_path):
    written = objects.write_model_files(tmp_path)
    shipped_dir = paths.models_dir() / "objects"
    shipped = sorted(p.name for p in shipped_dir.iterdir() if p.suffix in (".sdf", ".obj"))
    assert shipped == sorted(p.name for p in written) == sorted(p.name for p in tmp_path.iterdir())
    assert len(written) == 42
    for path in written:
        shipped_text = (shipped_dir / path.name).read_text(encoding="utf-8")
        _assert_same_model_text(path.read_text(encoding="utf-8"), shipped_text, path.name)


def test_non_catalog_objects_can_be_written_and_parsed_with_their_mesh(tmp_path):
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
    from pydrake.systems.framework import DiagramBuilder

    cone = objects.get("cone_d50_h80")
    written = objects.write_model_files(tmp_path, [cone])
    assert [p.name for p in written] == ["cone_d50_h80.sdf", "cone_d50_h80.obj"]
    plant, scene_graph = AddMultibodyPlantSceneGraph(DiagramBuilder(), 0.001)
    (instance,) = Parser(plant).AddModels(str(tmp_path / "cone_d50_h80.sdf"))
    plant.Finalize()
    body = plant.GetBodyByName("object", instance)
    assert body.default_mass() == pytest.approx(cone.mass, abs=1e-12)
    (geometry,) = plant.GetCollisionGeometriesForBody(body)
    shape = scene_graph.model_inspector().GetShape(geometry)
    assert Path(shape.source().path()) == tmp_path / "cone_d50_h80.obj"
    assert shape.GetConvexHull().num_vertices() == objects.FRUSTUM_MESH_SEGMENTS + 1  # rim and apex


def test_command_line_writes_the_model_files(tmp_path, capsys):
    assert shapes.main([str(tmp_path / "out")]) == 0
    assert "wrote 42 files" in capsys.readouterr().out
    assert (tmp_path / "out" / "cone_d60_h100.obj").is_file()


def test_sdf_text_poses_centred_primitives_and_names_the_link_object():
    cylinder_sdf = objects.get("cylinder_d40_h200").sdf()
    assert '<model name="cylinder_d40_h200">' in cylinder_sdf and '<link name="object">' in cylinder_sdf
    assert "<pose>0 0 0.1 0 0 0</pose>" in cylinder_sdf
    assert "<cylinder><radius>0.02</radius><length>0.2</length></cylinder>" in cylinder_sdf
    assert "<drake:mesh_resolution_hint>0.005</drake:mesh_resolution_hint>" in cylinder_sdf
    assert "<diffuse>1 0.45 0.05 1</diffuse>" in cylinder_sdf
    box_sdf = objects.get("block_31x62x100").sdf()
    assert "<box><size>0.031 0.062 0.1</size></box>" in box_sdf
    assert "<pose>0 0 0.05 0 0 0</pose>" in box_sdf
    assert "<uri>prism_s50_h120.obj</uri><drake:declare_convex/>" in objects.get("prism_s50_h120").sdf()


@pytest.fixture(scope="module")
def drake_scene():
    """All 30 shipped SDFs parsed offline by URL into one plant, over a compliant table top at z = 0."""
    from pydrake.geometry import AddCompliantHydroelasticProperties, Box, ProximityProperties
    from pydrake.math import RigidTransform
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, CoulombFriction
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.001)
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(paths.package_xml()))
    instances = {}
    for obj in CATALOG:
        url = f"package://{paths.PACKAGE_NAME}/objects/{obj.name}.sdf"
        (instances[obj.name],) = parser.AddModels(url=url)
    table = ProximityProperties()
    AddCompliantHydroelasticProperties(0.02, 1e6, table)
    plant.RegisterCollisionGeometry(
        plant.world_body(), RigidTransform([0.5, 0.5, -0.05]), Box(2.0, 2.0, 0.1), "table", table
    )
    plant.Finalize()
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    for i, obj in enumerate(CATALOG):
        body = plant.GetBodyByName("object", instances[obj.name])
        X_WO = RigidTransform([0.2 * (i % 6), 0.2 * (i // 6), -0.001])
        plant.SetFreeBodyPose(plant_context, body, X_WO)
    return plant, scene_graph, instances, context


def test_every_shipped_sdf_parses_into_one_body_with_the_analytic_mass_properties(drake_scene):
    plant, _, instances, _ = drake_scene
    for obj in CATALOG:
        bodies = plant.GetBodyIndices(instances[obj.name])
        assert len(bodies) == 1
        body = plant.get_body(bodies[0])
        assert body.name() == "object"
        assert body.default_mass() == pytest.approx(obj.mass, abs=1e-9)
        np.testing.assert_allclose(body.default_com(), obj.p_OCm, rtol=0.0, atol=1e-9)
        M_BBo = body.default_spatial_inertia()
        I_Cm = M_BBo.Shift(M_BBo.get_com()).CalcRotationalInertia().CopyToFullMatrix3()
        np.testing.assert_allclose(I_Cm, obj.I_Cm, rtol=0.0, atol=1e-12 * np.abs(obj.I_Cm).max())


def test_every_shipped_object_has_rigid_hydroelastic_collision_with_the_geometry_friction(drake_scene):
    from pydrake.geometry import HydroelasticContactRepresentation, Role

    plant, scene_graph, instances, context = drake_scene
    inspector = scene_graph.model_inspector()
    owner = {}
    for obj in CATALOG:
        body = plant.GetBodyByName("object", instances[obj.name])
        (geometry,) = plant.GetCollisionGeometriesForBody(body)
        owner[geometry] = obj.name
        props = inspector.GetProximityProperties(geometry)
        assert props.HasProperty("hydroelastic", "compliance_type")
        friction = props.GetProperty("material", "coulomb_friction")
        mu = materials.object_geometry_friction(obj)
        # exact: the SDF holds repr(mu) (plain scalar arithmetic of the frictions), which Drake
        # parses back to the same double; the dissipation is a constant
        assert friction.static_friction() == friction.dynamic_friction() == mu
        dissipation = props.GetProperty("material", "hunt_crossley_dissipation")
        assert dissipation == materials.OBJECT_HUNT_CROSSLEY_DISSIPATION
        assert inspector.GetPerceptionProperties(geometry) is None
        if obj.mesh_obj() is not None:  # the relative URI resolved next to the package:// SDF
            mesh_path = Path(inspector.GetShape(geometry).source().path())
            assert mesh_path == paths.models_dir() / "objects" / f"{obj.name}.obj"
        assert len(plant.GetVisualGeometriesForBody(body)) == 1
    # Each object sunk 1 mm into a compliant table makes exactly one hydroelastic contact surface.
    query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(context))
    surfaces = query.ComputeContactSurfaces(HydroelasticContactRepresentation.kPolygon)
    touching = sorted(owner.get(s.id_M(), owner.get(s.id_N())) for s in surfaces)
    assert touching == sorted(owner.values())
    assert inspector.NumGeometriesWithRole(Role.kProximity) == 31


# --- friction combination ---------------------------------------------------------------------------


def test_partner_friction_inverts_drakes_combination():
    for target, known in ((0.5, 1.0), (0.3, 1.0), (1.0, 1.0), (0.2, 0.15), (1.9, 1.0), (0.0, 0.7)):
        partner = materials.partner_friction(target, known)
        assert materials.combined_friction(partner, known) == pytest.approx(target, rel=1e-14)
    # exact: 2 * 1 * 1 / 2, and the explicit 0.0 for two frictionless surfaces
    assert materials.combined_friction(1.0, 1.0) == 1.0
    assert materials.combined_friction(0.5, 1.5) == pytest.approx(0.75)
    assert materials.combined_friction(0.0, 0.0) == 0.0
    assert materials.partner_friction(0.5, 1.0) == pytest.approx(1.0 / 3.0)
    unreachable = r"target friction 2\.0 cannot be reached with a partner of mu_known 1\.0"
    with pytest.raises(ValueError, match=unreachable):
        materials.partner_friction(2.0, 1.0)
    with pytest.raises(ValueError, match=r"mu1 must be a finite number >= 0, got -1"):
        materials.combined_friction(-1, 1.0)


def test_object_and_table_geometry_frictions_reproduce_the_pair_coefficients():
    for obj in CATALOG:
        mu_object = materials.object_geometry_friction(obj)
        mu_table = materials.table_geometry_friction(obj)
        fingertip_pair = materials.combined_friction(mu_object, materials.FINGERTIP_MU)
        assert fingertip_pair == pytest.approx(obj.friction_fingertip, rel=1e-14)
        table_pair = materials.combined_friction(mu_object, mu_table)
        assert table_pair == pytest.approx(obj.friction_table, rel=1e-14)
    block = objects.get("block_31x62x100")
    assert materials.object_geometry_friction(block) == 1.0  # exact: 1 * 1 / (2 - 1)
    assert materials.table_geometry_friction(block) == pytest.approx(0.3 / 1.7, rel=1e-14)


def test_model_directory_is_inside_the_package_models():
    assert Path(paths.models_dir(), "objects", "sphere_d72.sdf").is_file()
