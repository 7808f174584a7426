"""Tests of the shape classes: mass properties, symmetry, validation, names and summaries."""

import math

import numpy as np
import pytest
from object_samples import CATALOG, ONE_PER_KIND, ROTATING_KINDS, ROUNDING_M, cloud
from scipy import integrate
from scipy.stats import qmc

from adagrasp_drake import objects
from adagrasp_drake.objects import Cuboid, Cylinder, Frustum, Prism, Sphere


# --- mass properties ------------------------------------------------------------------------------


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
        """rho times the integral of f(p) over the prism: x across the triangle, y between sides."""
        half_width = lambda x: (rc - x) / math.sqrt(3.0)  # noqa: E731
        integrand = lambda z, y, x: f(np.array([x, y, z]))  # noqa: E731
        lower = lambda x: -half_width(x)  # noqa: E731
        opts = dict(epsabs=1e-16, epsrel=1e-11)
        value = integrate.tplquad(integrand, -0.5 * rc, rc, lower, half_width, 0.0, h, **opts)[0]
        return rho * value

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
    surface, _ = obj.closest_surface_point(cloud(obj, 4000, seed=3))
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
        [0.15 * cone.mass * 0.03**2 + 0.0375 * cone.mass * 0.1**2] * 2
        + [0.3 * cone.mass * 0.03**2],
        rtol=1e-12,
    )


@pytest.mark.parametrize("obj", CATALOG, ids=lambda obj: obj.name)
def test_max_distance_from_com_bounds_and_is_attained_by_surface_points(obj):
    surface, _ = obj.closest_surface_point(cloud(obj, 20000, seed=11))
    distances = np.linalg.norm(surface - obj.p_OCm, axis=1)
    assert distances.max() <= obj.max_distance_from_com + 1e-12
    assert distances.max() >= obj.max_distance_from_com - 1e-6


# --- symmetry -------------------------------------------------------------------------------------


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
    assert not objects.get("prism_s50_h120").rotating
    assert not objects.get("block_31x62x100").rotating


def test_prism_maps_onto_itself_under_its_symmetry_period():
    prism = objects.get("prism_s50_h120")
    c, s = math.cos(prism.symmetry_period), math.sin(prism.symmetry_period)
    points = cloud(prism, 500, seed=5)
    rotated = points @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]).T
    # m: the same distances up to rounding of the rotation (BLAS matrix product, libm cos/sin)
    np.testing.assert_allclose(
        prism.signed_distance(rotated), prism.signed_distance(points), rtol=0.0, atol=ROUNDING_M
    )



# --- construction, names and summaries ------------------------------------------------------------


INVALID = [
    (
        lambda: Cylinder(radius=-0.01, height=0.1),
        r"cylinder\.radius must be a finite number > 0 m, got -0\.01",
    ),
    (
        lambda: Cylinder(0.02, float("nan")),
        r"cylinder\.height must be a finite number > 0 m, got nan",
    ),
    (lambda: Prism(float("inf"), 0.1), r"prism\.side must be a finite number > 0 m, got inf"),
    (lambda: Sphere("big"), r"sphere\.radius must be a finite number > 0 m, got 'big'"),
    (lambda: Sphere(True), r"sphere\.radius must be a finite number > 0 m, got True"),
    (
        lambda: Frustum(0.03, -0.001, 0.1),
        r"frustum\.top_radius must be a finite number >= 0 m, got -0\.001",
    ),
    (
        lambda: Sphere(0.03, density=0),
        r"sphere\.density must be a finite number > 0 kg/m\^3, got 0",
    ),
    (
        lambda: Cuboid(0.03, 0.04, 0.05, friction_table=2.0),
        r"cuboid\.friction_table must be a finite number in \(0, 2\), got 2\.0",
    ),
    (
        lambda: Sphere(0.03, friction_fingertip=0.0),
        r"sphere\.friction_fingertip must be a finite number in \(0, 2\), got 0\.0",
    ),
    # Slippery fingertips leave the object geometry a low mu; the table's must stay reachable.
    (
        lambda: Sphere(0.03, friction_fingertip=0.2, friction_table=0.5),
        r"sphere\.friction_table must be < 2 \* 0\.111.*, got 0\.5",
    ),
    (
        lambda: Sphere(0.03, name="a ball"),
        r"sphere\.name must be a non-empty string.*, got 'a ball'",
    ),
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



def test_describe_gives_millimetres():
    # exact: describe() rounds the mm to 9 decimals, which gives the whole numbers here
    assert objects.get("sphere_d72").describe()["dimensions_mm"] == {"radius": 36.0}
    block_mm = objects.get("block_31x62x100").describe()["dimensions_mm"]
    assert block_mm == {"size_x": 31.0, "size_y": 62.0, "height": 100.0}
