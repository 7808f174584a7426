"""Tests of the model files: convex meshes, SDF text, the shipped files and Drake parsing them."""

import math
import re
from pathlib import Path

import numpy as np
import pytest
from object_samples import CATALOG

from adagrasp_drake import objects, paths
from adagrasp_drake.objects import materials, model_files

MESHED = [obj for obj in CATALOG if objects.mesh_text(obj) is not None]


def _parse_obj(text):
    vertices, faces = [], []
    for line in text.splitlines():
        if line.startswith("v "):
            vertices.append([float(v) for v in line.split()[1:]])
        elif line.startswith("f "):
            faces.append([int(i) - 1 for i in line.split()[1:]])
    return np.array(vertices), np.array(faces)


@pytest.mark.parametrize("obj", MESHED, ids=lambda obj: obj.name)
def test_convex_meshes_are_watertight_outward_and_on_the_true_surface(obj):
    vertices, faces = _parse_obj(objects.mesh_text(obj))
    np.testing.assert_allclose(obj.signed_distance(vertices), 0.0, atol=2e-12)
    directed = {(int(f[i]), int(f[(i + 1) % 3])) for f in faces for i in range(3)}
    assert len(directed) == 3 * len(faces)  # no directed edge twice: consistent winding
    # Every edge shared by two faces: watertight.
    assert all((b, a) in directed for a, b in directed)
    # Euler: a closed sphere-like surface.
    assert len(vertices) - len(directed) // 2 + len(faces) == 2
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
    assert objects.mesh_text(objects.get("sphere_d72")) is None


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
    assert model_files.main([str(tmp_path / "out")]) == 0
    assert "wrote 42 files" in capsys.readouterr().out
    assert (tmp_path / "out" / "cone_d60_h100.obj").is_file()


def test_sdf_text_poses_centred_primitives_and_names_the_link_object():
    cylinder_sdf = objects.sdf_text(objects.get("cylinder_d40_h200"))
    assert '<model name="cylinder_d40_h200">' in cylinder_sdf
    assert '<link name="object">' in cylinder_sdf
    assert "<pose>0 0 0.1 0 0 0</pose>" in cylinder_sdf
    assert "<cylinder><radius>0.02</radius><length>0.2</length></cylinder>" in cylinder_sdf
    assert "<drake:mesh_resolution_hint>0.005</drake:mesh_resolution_hint>" in cylinder_sdf
    assert "<diffuse>1 0.45 0.05 1</diffuse>" in cylinder_sdf
    box_sdf = objects.sdf_text(objects.get("block_31x62x100"))
    assert "<box><size>0.031 0.062 0.1</size></box>" in box_sdf
    assert "<pose>0 0 0.05 0 0 0</pose>" in box_sdf
    prism_sdf = objects.sdf_text(objects.get("prism_s50_h120"))
    assert "<uri>prism_s50_h120.obj</uri><drake:declare_convex/>" in prism_sdf


@pytest.fixture(scope="module")
def drake_scene():
    """All 30 shipped SDFs parsed offline by URL into one plant, over a compliant table at z = 0."""
    from pydrake.geometry import AddCompliantHydroelasticProperties, Box, ProximityProperties
    from pydrake.math import RigidTransform
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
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


def test_every_shipped_object_has_rigid_hydroelastic_collision_with_the_geometry_friction(
    drake_scene,
):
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
        if obj in MESHED:  # the relative URI resolved next to the package:// SDF
            mesh_path = Path(inspector.GetShape(geometry).source().path())
            assert mesh_path == paths.models_dir() / "objects" / f"{obj.name}.obj"
        assert len(plant.GetVisualGeometriesForBody(body)) == 1
    # Each object sunk 1 mm into a compliant table makes exactly one hydroelastic contact surface.
    query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(context))
    surfaces = query.ComputeContactSurfaces(HydroelasticContactRepresentation.kPolygon)
    touching = sorted(owner.get(s.id_M(), owner.get(s.id_N())) for s in surfaces)
    assert touching == sorted(owner.values())
    assert inspector.NumGeometriesWithRole(Role.kProximity) == 31



def test_model_directory_is_inside_the_package_models():
    assert Path(paths.models_dir(), "objects", "sphere_d72.sdf").is_file()
