"""Tests of the catalog: its 30 objects, lookup and parsing by name, and make by shape."""

import json

import numpy as np
import pytest
from object_samples import CATALOG, ROUNDING_M

from adagrasp_drake import objects, paths
from adagrasp_drake.objects import Cuboid, Cylinder, Frustum, Prism, Sphere

PAPER_OBJECTS = (
    "sphere_d72",
    "cylinder_d40_h200",
    "frustum_d60_d30_h100",
    "cone_d60_h100",
    "cuboid_40x60x200",
    "block_31x62x100",
    "prism_s50_h120",
)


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
    assert (cone.shape, cone.bottom_radius, cone.top_radius, cone.height) == (
        "frustum", 0.03, 0.0, 0.1
    )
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
    [
        "torus_d50", "sphere_72", "sphere_d", "cuboid_30x45", "Sphere_d50", "sphere_d-5",
        "sphere_dnan", "",
    ],
)
def test_get_rejects_unknown_names_listing_the_patterns(name):
    pattern = r"object must be a catalog name or match one of sphere_d<D>, .*prism_s<S>_h<H>"
    with pytest.raises(ValueError, match=pattern):
        objects.get(name)


def test_get_rejects_non_positive_sizes_naming_the_field():
    pattern = r"^sphere\.radius must be a finite number > 0 m, got 0\.0$"
    with pytest.raises(ValueError, match=pattern):
        objects.get("sphere_d0")
    with pytest.raises(ValueError, match=r"cuboid\.size_y must be a finite number > 0 m"):
        objects.get("cuboid_30x0x90")
    with pytest.raises(ValueError, match=r"frustum\.top_radius .*other than bottom_radius"):
        objects.get("frustum_d30_d30_h100")



def test_make_builds_objects_from_sizes_in_metres():
    cylinder = objects.make("cylinder", radius=0.02, height=0.2)
    assert cylinder == objects.get("cylinder_d40_h200")  # exact: 40 / 2000 rounds to 0.02
    cone = objects.make("frustum", bottom_radius=0.0275, top_radius=0.0, height=0.0805)
    assert cone.name == "cone_d55_h80.5"
    assert objects.make("prism", name="wedge", side=0.05, height=0.12).name == "wedge"
    shapes = "sphere, cylinder, frustum, cuboid, prism"
    with pytest.raises(ValueError, match=rf"shape must be one of {shapes}, got 'cone'"):
        objects.make("cone", bottom_radius=0.03, height=0.1)
    pattern = r"sphere has no dimension 'diameter'; its dimensions \(m\) are"
    with pytest.raises(ValueError, match=pattern):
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
