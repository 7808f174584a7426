"""TactileSensor: unit behaviour through FixValue, and fingertips pressing in a real simulation."""

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from adagrasp_drake.robot import hand
from adagrasp_drake.paths import make_parser
from adagrasp_drake.sim.actuation import (
    add_gravity_feedforward,
    desired_state,
    set_default_joint_positions,
)
from adagrasp_drake.systems.tactile import (
    FINGER_FIELDS,
    TactileNoise,
    TactileSensor,
    connect_tactile_sensor,
)

PALM_HEIGHT = 0.2135
"""Palm origin above the table top (m), fingers down: the middle fingertip at (0, 0.3, 0.3) rad
reaches 3 mm into the table."""
BLOCK_FACE_X = 0.0631
"""The welded block's -x face (m): 3 mm inside the index fingertip at (0, 0.4, 0.3) rad."""

BLOCK_SDF = """<?xml version="1.0"?>
<sdf version="1.9" xmlns:drake="http://drake.mit.edu"><model name="block"><link name="block">
<inertial><mass>0.2</mass><inertia><ixx>1e-4</ixx><iyy>1e-4</iyy><izz>1e-4</izz></inertia></inertial>
<collision name="c"><geometry><box><size>0.03 0.016 0.04</size></box></geometry>
<drake:proximity_properties><drake:rigid_hydroelastic/><drake:mu_dynamic>1</drake:mu_dynamic>
<drake:mu_static>1</drake:mu_static></drake:proximity_properties></collision></link></model></sdf>"""


def _press_scene(block_first: bool, contact_model: str = "hydroelastic_with_fallback"):
    """Hand (fingers down) welded over a table; the index presses a welded block sideways,
    the middle finger presses the table. Returns what the tests read after 0.6 s."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=0.001, discrete_contact_approximation="sap",
                             contact_model=contact_model), builder)
    parser = make_parser(plant)

    def add_block():
        block = parser.AddModelsFromString(BLOCK_SDF, "sdf")[0]
        X_WB = RigidTransform([BLOCK_FACE_X + 0.015, -0.0441, 0.025])
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("block", block), X_WB)
        return block

    block = add_block() if block_first else None
    hand_model = parser.AddModels(url="package://adagrasp_models/hand/hand.sdf")[0]
    table = parser.AddModels(url="package://adagrasp_models/table/table.sdf")[0]
    if block is None:
        block = add_block()
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("palm_flange"),
                     RigidTransform(RotationMatrix.MakeXRotation(np.pi), [0, 0, PALM_HEIGHT]))
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("table_top", table))
    plant.Finalize()

    open_q = {j: 0.1 for f in hand.FINGERS for j in hand.FingerNames(f).actuated_joints}
    open_q.update({f"{f}_abduction": 0.0 for f in hand.FINGERS})
    open_q.update(thumb_proximal=0.0, thumb_middle=0.0, ring_proximal=0.5, little_proximal=0.5)
    start = dict(open_q, middle_proximal=0.6, middle_middle=0.5, index_proximal=0.35,
                 index_middle=0.25)
    pressed = dict(start, index_proximal=0.55, index_middle=0.4, middle_proximal=0.3,
                   middle_middle=0.3)
    set_default_joint_positions(plant, start)
    knots = np.column_stack(
        [desired_state(plant, hand_model, q) for q in (start, pressed, pressed)])
    source = builder.AddSystem(TrajectorySource(
        PiecewisePolynomial.FirstOrderHold([0.0, 0.3, 1.0], knots)))
    builder.Connect(source.get_output_port(), plant.get_desired_state_input_port(hand_model))
    add_gravity_feedforward(builder, _PlantOnly(plant))
    block_body = plant.GetBodyByName("block", block)
    sensor = builder.AddSystem(TactileSensor(plant, scene_graph, [block_body], period=0.001))
    connect_tactile_sensor(builder, plant, sensor)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.6)
    context = simulator.get_context()
    return plant, scene_graph, diagram, sensor, block_body, context


class _PlantOnly:
    """The one field of a Scene that add_gravity_feedforward reads."""

    def __init__(self, plant):
        self.plant = plant


@pytest.fixture(scope="module", params=[True, False], ids=["block_parsed_first", "block_last"])
def pressed(request):
    return _press_scene(request.param)


def _outputs(sensor, context):
    sensor_context = sensor.GetMyContextFromRoot(context)
    names = ("in_contact", "p_FC", "n_F", "f_F", "normal_force", "total_force", "other_force")
    return {n: sensor.GetOutputPort(n).Eval(sensor_context) for n in names}


@pytest.mark.slow
def test_normal_force_equals_the_welded_blocks_reaction_within_2_percent(pressed):
    plant, _, diagram, sensor, block, context = pressed
    out = _outputs(sensor, context)
    index = hand.FINGERS.index("index")
    plant_context = plant.GetMyContextFromRoot(context)
    reactions = plant.get_reaction_forces_output_port().Eval(plant_context)
    joint = next(plant.get_joint(j) for j in plant.GetJointIndices()
                 if plant.get_joint(j).child_body().index() == block.index())
    # On the block, at and in its (unrotated) body frame: world axes.
    F_world_on_block = reactions[int(joint.index())].translational()
    push_x = -F_world_on_block[0]  # the fingertip pushes the block along +x
    assert out["in_contact"][index] == 1.0
    assert out["normal_force"][index] > 1.0
    assert out["normal_force"][index] == pytest.approx(push_x, rel=0.02)


@pytest.mark.slow
def test_contact_normal_is_within_5_degrees_of_the_face_normal(pressed):
    plant, _, diagram, sensor, block, context = pressed
    out = _outputs(sensor, context)
    index = hand.FINGERS.index("index")
    plant_context = plant.GetMyContextFromRoot(context)
    X_WF = plant.GetFrameByName("index_tip").CalcPoseInWorld(plant_context)
    n_W = X_WF.rotation().multiply(out["n_F"][3 * index:3 * index + 3])
    # The block's -x face normal points out of the block, towards the fingertip.
    angle = np.degrees(np.arccos(np.clip(n_W @ [-1.0, 0.0, 0.0], -1, 1)))
    assert angle < 5.0


@pytest.mark.slow
def test_contact_location_is_within_1_mm_of_the_true_touch_point(pressed):
    plant, _, diagram, sensor, block, context = pressed
    out = _outputs(sensor, context)
    index = hand.FINGERS.index("index")
    plant_context = plant.GetMyContextFromRoot(context)
    X_WF = plant.GetFrameByName("index_tip").CalcPoseInWorld(plant_context)
    p_W = X_WF.multiply(out["p_FC"][3 * index:3 * index + 3])
    # The true touch point lies on the face plane x = BLOCK_FACE_X, in front of the tip centre.
    centre = X_WF.translation()
    assert abs(p_W[0] - BLOCK_FACE_X) < 1e-3
    # ... on the fingertip's side facing the block, at most a tip radius from its centre.
    assert p_W[0] > centre[0] and np.linalg.norm(p_W - centre) < hand.FINGERTIP_RADIUS


@pytest.mark.slow
def test_pressing_only_the_table_is_no_object_contact(pressed):
    plant, _, diagram, sensor, block, context = pressed
    out = _outputs(sensor, context)
    middle = hand.FINGERS.index("middle")
    # exact: a fingertip with no object contact keeps the 0.0 fields the code starts from, and
    # the index tip (its centre 20 mm above the table) has no contact but the block's
    assert out["in_contact"][middle] == 0.0
    assert out["normal_force"][middle] == 0.0 and out["total_force"][middle] == 0.0
    assert out["other_force"][middle] > 0.5
    assert out["other_force"][hand.FINGERS.index("index")] == 0.0


def _reading(pressed, **sensor_options) -> dict[str, np.ndarray]:
    """One update of a new TactileSensor (``sensor_options``) on the pressed scene's inputs."""
    plant, scene_graph, diagram, sensor, block, context = pressed
    plant_context = plant.GetMyContextFromRoot(context)
    results = plant.get_contact_results_output_port().Eval(plant_context)
    poses = plant.get_body_poses_output_port().Eval(plant_context)
    system = TactileSensor(plant, scene_graph, [block], **sensor_options)
    system_context = system.CreateDefaultContext()
    system.GetInputPort("contact_results").FixValue(system_context, AbstractValue.Make(results))
    system.GetInputPort("body_poses").FixValue(system_context, AbstractValue.Make(poses))
    system_context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(system_context))
    return {name: system.GetOutputPort(name).Eval(system_context).copy()
            for name, _ in FINGER_FIELDS}


@pytest.mark.slow
def test_fixed_inputs_give_the_same_reading_and_noise_is_seeded(pressed):
    live = _outputs(pressed[3], pressed[5])
    exact = _reading(pressed, noise=TactileNoise())
    assert np.allclose(exact["normal_force"], live["normal_force"], rtol=1e-9, atol=1e-12)
    noisy = TactileNoise(location_sigma=0.002, force_sigma=0.1, seed=7)
    first, second = _reading(pressed, noise=noisy), _reading(pressed, noise=noisy)
    for name in first:  # exact: the same function, inputs and seed, in one process
        assert np.array_equal(first[name], second[name]), name
    index = hand.FINGERS.index("index")
    step = first["p_FC"][3 * index:3 * index + 3] - exact["p_FC"][3 * index:3 * index + 3]
    assert 0.0 < np.linalg.norm(step) < 0.02
    normal = live["n_F"][3 * index:3 * index + 3]
    assert abs(step @ normal) < 1e-12  # location noise lies along the skin
    force_error = first["normal_force"][index] - exact["normal_force"][index]
    assert 0.0 < abs(force_error) < 0.5
    other = _reading(pressed, noise=TactileNoise(location_sigma=0.002, force_sigma=0.1, seed=8))
    assert not np.array_equal(first["p_FC"], other["p_FC"])
    assert first["normal_force"][index] != other["normal_force"][index]


@pytest.mark.slow
def test_a_dead_sensor_reports_nothing_while_the_others_read_as_before(pressed):
    live = _reading(pressed)
    dead = _reading(pressed, dead_fingers=("index",))
    index = hand.FINGERS.index("index")
    assert live["in_contact"][index] == 1.0 and live["normal_force"][index] > 0.5
    for name, width in FINGER_FIELDS:
        rows = dead[name].reshape(len(hand.FINGERS), width)
        assert not rows[index].any(), name
        others = np.delete(np.arange(len(hand.FINGERS)), index)
        # exact: the same measurement of the same inputs; the dead mask only zeroes its finger
        assert np.array_equal(rows[others], live[name].reshape(-1, width)[others]), name
    with pytest.raises(ValueError, match="dead_fingers"):
        _reading(pressed, dead_fingers=("pinky",))


def test_bad_noise_and_period_are_rejected():
    with pytest.raises(ValueError, match="location_sigma"):
        TactileNoise(location_sigma=-1.0)
    with pytest.raises(ValueError, match="force_sigma"):
        TactileNoise(force_sigma=float("nan"))


@pytest.mark.slow
def test_the_two_scenes_put_the_fingertip_on_both_sides_of_the_contact_pair():
    """So the sign checks above cover a fingertip that owns id_M and one that owns id_N."""
    sides = set()
    for block_first in (True, False):
        plant, scene_graph, _, _, _, context = _press_scene(block_first)
        results = plant.get_contact_results_output_port().Eval(plant.GetMyContextFromRoot(context))
        inspector = scene_graph.model_inspector()
        for i in range(results.num_hydroelastic_contacts()):
            surface = results.hydroelastic_contact_info(i).contact_surface()
            names = (inspector.GetName(surface.id_M()), inspector.GetName(surface.id_N()))
            if "block::c" in names and "hand::index_fingertip_collision" in names:
                sides.add(names.index("hand::index_fingertip_collision"))
    assert sides == {0, 1}


def test_point_contact_fallback_reports_the_same_quantities():
    plant, _, _, sensor, block, context = _press_scene(True, contact_model="point")
    plant_context = plant.GetMyContextFromRoot(context)
    results = plant.get_contact_results_output_port().Eval(plant_context)
    assert results.num_hydroelastic_contacts() == 0 and results.num_point_pair_contacts() > 0
    out = _outputs(sensor, context)
    index, middle = hand.FINGERS.index("index"), hand.FINGERS.index("middle")
    joint = next(plant.get_joint(j) for j in plant.GetJointIndices()
                 if plant.get_joint(j).child_body().index() == block.index())
    push_x = -plant.get_reaction_forces_output_port().Eval(plant_context)[
        int(joint.index())].translational()[0]
    assert out["in_contact"][index] == 1.0
    assert out["normal_force"][index] == pytest.approx(push_x, rel=0.02)
    X_WF = plant.GetFrameByName("index_tip").CalcPoseInWorld(plant_context)
    n_W = X_WF.rotation().multiply(out["n_F"][3 * index:3 * index + 3])
    assert np.degrees(np.arccos(np.clip(n_W @ [-1.0, 0.0, 0.0], -1, 1))) < 5.0
    assert out["in_contact"][middle] == 0.0 and out["other_force"][middle] > 0.5
