"""The full hydroelastic plant: structure, materials, and the robot's position loops in motion."""

import numpy as np
import pytest
from pydrake.geometry import TriangleSurfaceMesh, VolumeMesh
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, EventStatus
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from adagrasp_drake import objects

from adagrasp_drake.objects import materials

from adagrasp_drake.robot import hand
from adagrasp_drake.robot.arm_ik import solve_palm_pose
from adagrasp_drake.robot.finger_kinematics import FINGER
from adagrasp_drake.paths import models_dir
from adagrasp_drake.sim.actuation import (
    add_gravity_feedforward,
    desired_state,
    set_default_joint_positions,
)
from adagrasp_drake.sim.scene import SceneConfig, add_scene
from adagrasp_drake.robot.joints import ARM_JOINTS
from adagrasp_drake.sim.show import build_holding_scene


@pytest.fixture(scope="module")
def holding():
    return build_holding_scene(SceneConfig(object="sphere_d72"))


def test_plant_has_7_arm_joints_20_finger_joints_22_actuators_5_couplers(holding):
    plant, scene = holding.scene.plant, holding.scene
    arm = [plant.get_joint(j) for j in plant.GetJointIndices(scene.arm)
           if plant.get_joint(j).num_velocities() == 1]
    fingers = [plant.get_joint(j) for j in plant.GetJointIndices(scene.hand)
               if plant.get_joint(j).num_velocities() == 1]
    assert [j.name() for j in arm] == list(ARM_JOINTS)
    assert len(fingers) == 20
    assert plant.num_actuators() == 22
    assert plant.num_constraints() == 5
    assert plant.get_discrete_contact_approximation().name == "kSap"
    assert plant.get_contact_model().name == "kHydroelasticWithFallback"


def test_no_model_refers_to_the_downloaded_drake_models_package():
    texts = [p.read_text() for p in models_dir().rglob("*.sdf")]
    assert len(texts) >= 33
    assert not any("drake_models" in t for t in texts)


def _friction(scene, body):
    inspector = scene.scene_graph.model_inspector()
    (geometry,) = scene.plant.GetCollisionGeometriesForBody(body)
    props = inspector.GetProximityProperties(geometry)
    return props.GetProperty("material", "coulomb_friction").dynamic_friction()


@pytest.mark.parametrize("name", ["sphere_d72", "block_31x62x100"])
def test_drake_combines_geometry_frictions_into_the_objects_own(name):
    scene = add_scene(DiagramBuilder(), SceneConfig(object=name))
    plant, obj = scene.plant, objects.get(name)
    mu_object = _friction(scene, scene.object_body)
    mu_table = _friction(scene, plant.GetBodyByName("table", scene.table))
    mu_tip = _friction(scene, plant.GetBodyByName("index_fingertip"))
    assert materials.combined_friction(mu_object, mu_table) == pytest.approx(obj.friction_table)
    assert materials.combined_friction(mu_object, mu_tip) == pytest.approx(obj.friction_fingertip)
    inspector = scene.scene_graph.model_inspector()
    (object_geometry,) = plant.GetCollisionGeometriesForBody(scene.object_body)
    (tip_geometry,) = plant.GetCollisionGeometriesForBody(plant.GetBodyByName("index_fingertip"))
    assert isinstance(inspector.maybe_get_hydroelastic_mesh(object_geometry), TriangleSurfaceMesh)
    assert isinstance(inspector.maybe_get_hydroelastic_mesh(tip_geometry), VolumeMesh)


def test_a_heavier_slipperier_object_is_simulated_while_the_scene_keeps_the_model():
    scene = add_scene(DiagramBuilder(), SceneConfig(object="block_31x62x100"), mass_scale=3.0,
                      friction_scale=0.4)
    plant, model = scene.plant, objects.get("block_31x62x100")
    assert scene.object_model is model
    body = scene.object_body
    assert body.default_mass() == pytest.approx(3.0 * model.mass)
    inertia = body.default_rotational_inertia().CopyToFullMatrix3()
    I_Bo = model.I_Cm + model.mass * (np.dot(model.p_OCm, model.p_OCm) * np.eye(3)
                                      - np.outer(model.p_OCm, model.p_OCm))
    assert inertia == pytest.approx(3.0 * I_Bo)
    mu_object = _friction(scene, body)
    mu_table = _friction(scene, plant.GetBodyByName("table", scene.table))
    mu_tip = _friction(scene, plant.GetBodyByName("index_fingertip"))
    assert materials.combined_friction(mu_object, mu_tip) == pytest.approx(
        0.4 * model.friction_fingertip)
    assert materials.combined_friction(mu_object, mu_table) == pytest.approx(
        0.4 * model.friction_table)


def test_object_starts_at_its_true_pose(holding):
    scene = add_scene(DiagramBuilder(), SceneConfig(object="cuboid_40x60x200"))
    context = scene.plant.CreateDefaultContext()
    # exact: X_WO_true has the identity rotation (the identity quaternion gives it back exactly)
    # and its translation passes through the floating joint unchanged
    assert scene.object_body.EvalPoseInWorld(context).IsExactlyEqualTo(scene.X_WO_true)


def _track(simulator, plant, plant_context, probe):
    """Run ``probe(plant_context)`` after every step; return the values."""
    values = []

    def monitor(_):
        values.append(probe(plant_context))
        return EventStatus.Succeeded()

    simulator.set_monitor(monitor)
    return values


def test_arm_holds_the_commanded_palm_pose_within_1_mm_from_the_first_instant(holding):
    simulator = Simulator(holding.diagram)
    plant = holding.scene.plant
    plant_context = plant.GetMyContextFromRoot(simulator.get_mutable_context())
    palm = plant.GetFrameByName("palm_flange")
    p0 = palm.CalcPoseInWorld(plant_context).translation().copy()
    drift = _track(simulator, plant, plant_context,
                   lambda c: np.linalg.norm(palm.CalcPoseInWorld(c).translation() - p0))
    simulator.AdvanceTo(0.5)
    assert len(drift) >= 500
    assert max(drift) < 1e-3


def _coupler_gaps(plant, c):
    return [abs(plant.GetJointByName(f"{f}_distal").get_angle(c)
                - plant.GetJointByName(f"{f}_middle").get_angle(c)) for f in hand.FINGERS]


def test_distal_joint_follows_the_middle_joint_while_moving_and_pressing_the_table():
    """The middle finger closes from flexed to a target 4 mm inside the table and presses."""
    builder = DiagramBuilder()
    scene = add_scene(builder, SceneConfig(object="sphere_d72"))
    plant = scene.plant
    start = {"abduction": 0.0, "proximal": 0.9, "middle": 0.6}
    target = np.array([0.0, 0.4, 0.4])
    fingers = {j: start[j.split("_", 1)[1]] for f in hand.FINGERS
               for j in hand.FingerNames(f).actuated_joints}
    set_default_joint_positions(plant, fingers)
    # Palm pointing down beside the object, so that the middle fingertip at `target` would
    # reach 4 mm below the table top.
    tip_P = hand.FINGER_BASES["middle"].multiply(FINGER.forward(target))
    height = tip_P[2] + hand.FINGERTIP_RADIUS - 0.004
    R_WP = RotationMatrix.MakeXRotation(np.pi)
    X_WP = RigidTransform(R_WP, [0.55 - tip_P[0], 0.15 + tip_P[1], height])
    arm_q = solve_palm_pose(plant, plant.CreateDefaultContext(), X_WP)
    set_default_joint_positions(plant, arm_q)
    add_gravity_feedforward(builder, scene)
    arm = builder.AddSystem(ConstantVectorSource(desired_state(plant, scene.arm, arm_q)))
    builder.Connect(arm.get_output_port(), plant.get_desired_state_input_port(scene.arm))
    closed = dict(fingers, middle_proximal=target[1], middle_middle=target[2])
    knots = np.column_stack([desired_state(plant, scene.hand, fingers)[:15],
                             desired_state(plant, scene.hand, fingers)[:15],
                             desired_state(plant, scene.hand, closed)[:15],
                             desired_state(plant, scene.hand, closed)[:15]])
    trajectory = PiecewisePolynomial.FirstOrderHold([0.0, 0.05, 0.35, 1.0], knots)
    fingers_source = builder.AddSystem(TrajectorySource(trajectory, output_derivative_order=1))
    builder.Connect(fingers_source.get_output_port(),
                    plant.get_desired_state_input_port(scene.hand))
    diagram = builder.Build()

    simulator = Simulator(diagram)
    plant_context = plant.GetMyContextFromRoot(simulator.get_mutable_context())
    tip = plant.GetBodyByName("middle_fingertip")

    def probe(c):
        force = plant.get_contact_results_output_port().Eval(c)
        table_force = sum(
            np.linalg.norm(force.hydroelastic_contact_info(i).F_Ac_W().translational())
            for i in range(force.num_hydroelastic_contacts()))
        return diagram_time(c), max(_coupler_gaps(plant, c)), table_force

    def diagram_time(c):
        return c.get_time()

    samples = _track(simulator, plant, plant_context, probe)
    simulator.AdvanceTo(0.8)
    times, gaps, forces = map(np.array, zip(*samples))
    moving = (times > 0.05) & (times < 0.35)
    pressing = times > 0.5
    assert np.max(gaps[moving]) < 1e-4
    assert np.min(forces[pressing]) > 1.0, "the fingertip must really press the table"
    assert np.max(gaps[pressing]) < 1e-4
    assert tip.EvalPoseInWorld(plant_context).translation()[2] < 0.02


def test_an_object_outside_the_catalog_is_built_from_its_name():
    builder = DiagramBuilder()
    scene = add_scene(builder, SceneConfig(object="prism_s55_h95"), robot=False)
    assert scene.object_body.default_mass() == pytest.approx(objects.get("prism_s55_h95").mass)
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(0.2)
    context = scene.plant.GetMyContextFromRoot(simulator.get_context())
    assert abs(scene.object_body.EvalPoseInWorld(context).translation()[2]) < 2e-3


@pytest.mark.slow
@pytest.mark.parametrize("name", [o.name for o in objects.catalog()])
def test_the_open_hand_can_be_held_over_every_catalog_object(name):
    held = build_holding_scene(SceneConfig(object=name))
    plant = held.scene.plant
    context = plant.CreateDefaultContext()
    palm = plant.GetFrameByName("palm_flange").CalcPoseInWorld(context).translation()
    top = held.scene.X_WO_nominal.translation()[2] + held.scene.object_model.height
    assert palm[2] == pytest.approx(top + 0.25, abs=2e-5)
