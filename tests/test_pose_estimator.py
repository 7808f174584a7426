"""ContactPoseEstimator: latching on request, and the estimate from a real simulated touch."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from adagrasp_drake.control.messages import NO_ESTIMATE, EstimateRequest
from adagrasp_drake.robot import hand
from adagrasp_drake.robot.arm_ik import palm_over_object, solve_palm_pose
from adagrasp_drake.sim.actuation import (
    add_gravity_feedforward,
    desired_state,
    set_default_joint_positions,
)
from adagrasp_drake.sim.scene import PoseErrorConfig, SceneConfig, add_scene
from adagrasp_drake.sensing.contact_kinematics import RobotKinematics, TouchReading, world_contacts
from adagrasp_drake.sensing.search import CLEARANCE, SweptPath
from adagrasp_drake.systems.pose_estimator import TOUCH_HOLD, ContactPoseEstimator, EncoderNoise
from adagrasp_drake.systems.tactile import TactileSensor, connect_tactile_sensor

TOUCH_FINGERS = ("thumb", "index", "middle", "ring")


class RequestAt(LeafSystem):
    """Outputs ``EstimateRequest()`` (nothing asked) before ``t_request`` and request 1 from it."""

    def __init__(self, t_request: float):
        super().__init__()
        self.DeclareAbstractOutputPort(
            "request", lambda: AbstractValue.Make(EstimateRequest()),
            lambda context, out: out.set_value(EstimateRequest(
                1 if context.get_time() >= t_request else 0)),
            prerequisites_of_calc={self.time_ticket()})


def _touch_scene():
    """The palm 200 mm above the Φ72 sphere's nominal centre, fingers down; the sphere stands at
    (15, -10) mm. Thumb, index, middle and ring close slowly by joint commands until they touch.
    The estimator is asked once, at 0.9 s."""
    builder = DiagramBuilder()
    scene = add_scene(builder, SceneConfig(object="sphere_d72",
                                           pose_error=PoseErrorConfig(dx_mm=15.0, dy_mm=-10.0)))
    plant = scene.plant
    open_q = {j: 0.0 for f in hand.FINGERS for j in hand.FingerNames(f).actuated_joints}
    closed = dict(open_q)
    for f in TOUCH_FINGERS:
        closed.update({f"{f}_proximal": 0.32, f"{f}_middle": 0.26})
    set_default_joint_positions(plant, open_q)
    X_WP = palm_over_object(scene.X_WO_nominal, scene.object_model.height, clearance=0.164,
                            grasp_centre_x=0.06)
    arm_q = solve_palm_pose(plant, plant.CreateDefaultContext(), X_WP)
    set_default_joint_positions(plant, arm_q)
    add_gravity_feedforward(builder, scene)
    arm = builder.AddSystem(ConstantVectorSource(desired_state(plant, scene.arm, arm_q)))
    builder.Connect(arm.get_output_port(), plant.get_desired_state_input_port(scene.arm))
    knots = np.column_stack([desired_state(plant, scene.hand, q) for q in (open_q, closed, closed)])
    fingers = builder.AddSystem(TrajectorySource(
        PiecewisePolynomial.FirstOrderHold([0.0, 0.8, 2.0], knots)))
    builder.Connect(fingers.get_output_port(), plant.get_desired_state_input_port(scene.hand))
    sensor = builder.AddSystem(TactileSensor(plant, scene.scene_graph, [scene.object_body]))
    connect_tactile_sensor(builder, plant, sensor)
    estimator = builder.AddSystem(ContactPoseEstimator(
        plant, scene.arm, scene.hand, scene.object_model, scene.X_WO_nominal))
    builder.Connect(plant.get_state_output_port(scene.arm), estimator.GetInputPort("arm_state"))
    builder.Connect(plant.get_state_output_port(scene.hand), estimator.GetInputPort("hand_state"))
    for name in ("in_contact", "p_FC", "n_F"):
        builder.Connect(sensor.GetOutputPort(name), estimator.GetInputPort(name))
    request = builder.AddSystem(RequestAt(0.9))
    builder.Connect(request.get_output_port(), estimator.GetInputPort("request"))
    diagram = builder.Build()
    return scene, sensor, estimator, diagram


@pytest.fixture(scope="module")
def touched():
    scene, sensor, estimator, diagram = _touch_scene()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant_context = scene.plant.GetMyContextFromRoot(context)
    estimator_context = estimator.GetMyContextFromRoot(context)
    simulator.AdvanceTo(0.895)
    before = estimator.GetOutputPort("served_request").Eval(estimator_context)[0]
    simulator.AdvanceTo(0.9)  # the estimator's update at 0.9 s latches
    X_WO_at_latch = scene.object_body.EvalPoseInWorld(plant_context)
    simulator.AdvanceTo(0.95)
    return scene, estimator, estimator_context, X_WO_at_latch, before


def test_estimate_from_kinematics_and_tactile_data_is_within_1_mm_of_the_pose_at_latching(touched):
    scene, estimator, context, X_WO_at_latch, _ = touched
    estimate = estimator.GetOutputPort("estimate").Eval(context)
    assert estimate.valid, estimate
    assert len(estimate.contacts_used) >= 3
    # The sphere's centre shift at the latch, in the nominal object frame. (The fingers also
    # rolled it, which moves the frame origin at its bottom: the centre is what contacts see.)
    centre = scene.object_model.p_OCm
    true_shift = (scene.X_WO_nominal.inverse().multiply(X_WO_at_latch.multiply(centre))
                  - centre)[:2]
    assert np.linalg.norm(true_shift - [0.015, -0.010]) > 1e-3  # the fingers did move it
    assert np.hypot(estimate.dx - true_shift[0], estimate.dy - true_shift[1]) < 1e-3
    vector = estimator.GetOutputPort("pose_error").Eval(context)
    assert vector[:2] == pytest.approx([estimate.dx, estimate.dy])
    assert vector[3] == 1.0


def test_estimator_answers_a_request_once_and_says_which(touched):
    _, estimator, context, _, before = touched
    assert before == 0.0
    assert estimator.GetOutputPort("served_request").Eval(context)[0] == 1.0


def test_estimator_with_fixed_inputs_latches_only_on_a_new_request_id(touched):
    scene, estimator, live_context, _, _ = touched
    plant = scene.plant
    system = ContactPoseEstimator(plant, scene.arm, scene.hand, scene.object_model,
                                  scene.X_WO_nominal, encoder_noise=EncoderNoise(1e-3, seed=3))
    context = system.CreateDefaultContext()
    for name in ("arm_state", "hand_state", "in_contact", "p_FC", "n_F"):
        system.GetInputPort(name).FixValue(
            context, estimator.GetInputPort(name).Eval(live_context))
    system.GetInputPort("request").FixValue(context, AbstractValue.Make(EstimateRequest()))
    simulator = Simulator(system, context)
    simulator.AdvanceTo(0.05)
    assert system.GetOutputPort("served_request").Eval(context)[0] == 0.0
    assert system.GetOutputPort("estimate").Eval(context) == NO_ESTIMATE
    assert not system.GetOutputPort("pose_error").Eval(context).any()
    system.GetInputPort("request").FixValue(context, AbstractValue.Make(EstimateRequest(4)))
    simulator.AdvanceTo(0.1)
    first = system.GetOutputPort("estimate").Eval(context)
    assert system.GetOutputPort("served_request").Eval(context)[0] == 4.0
    assert first.valid
    # Encoder noise of 1 mrad moves the estimate, but deterministically for the seed.
    exact = estimator.GetOutputPort("estimate").Eval(live_context)
    assert 0 < np.hypot(first.dx - exact.dx, first.dy - exact.dy) < 5e-3
    again = ContactPoseEstimator(plant, scene.arm, scene.hand, scene.object_model,
                                 scene.X_WO_nominal, encoder_noise=EncoderNoise(1e-3, seed=3))
    context2 = again.CreateDefaultContext()
    for name in ("arm_state", "hand_state", "in_contact", "p_FC", "n_F"):
        again.GetInputPort(name).FixValue(context2, estimator.GetInputPort(name).Eval(live_context))
    again.GetInputPort("request").FixValue(context2, AbstractValue.Make(EstimateRequest(4)))
    Simulator(again, context2).AdvanceTo(0.05)
    second = again.GetOutputPort("estimate").Eval(context2)
    # exact: the same seed and the same inputs through the same code in one process
    assert (second.dx, second.dy) == (first.dx, first.dy)


def test_a_refused_estimate_carries_the_search_pose_from_the_contacts_and_the_swept_paths(touched):
    """One finger's contact alone (the others' flags cleared) cannot place the sphere: the
    estimate is refused and carries the search pose, which puts that contact on the surface; a
    swept path through where the sphere would then be moves the search pose off it; the path
    alone, without a contact, still gives one."""
    scene, estimator, live_context, _, _ = touched
    obj = scene.object_model
    valid = estimator.GetOutputPort("estimate").Eval(live_context)
    assert valid.valid and valid.search is None
    flags = np.array(estimator.GetInputPort("in_contact").Eval(live_context))
    assert flags.sum() >= 3
    only = np.zeros_like(flags)
    only[np.flatnonzero(flags)[0]] = 1.0

    def answer(swept, flags=only):
        system = ContactPoseEstimator(scene.plant, scene.arm, scene.hand, obj,
                                      scene.X_WO_nominal)
        context = system.CreateDefaultContext()
        for name in ("arm_state", "hand_state", "p_FC", "n_F"):
            system.GetInputPort(name).FixValue(
                context, estimator.GetInputPort(name).Eval(live_context))
        system.GetInputPort("in_contact").FixValue(context, flags)
        system.GetInputPort("request").FixValue(
            context, AbstractValue.Make(EstimateRequest(1, swept=swept)))
        Simulator(system, context).AdvanceTo(0.02)
        latched = context.get_abstract_state(0).get_value()
        return system.GetOutputPort("estimate").Eval(context), latched.contacts

    refused, contacts = answer(())
    assert not refused.valid and refused.search is not None
    assert any(n.startswith("search pose") for n in refused.notes)
    X_WO = scene.X_WO_nominal.multiply(refused.search.transform())
    point = X_WO.inverse().multiply(contacts[0].point)
    assert abs(obj.signed_distance(point)) < 5e-4
    # A fingertip that swept straight through the sphere's centre there met nothing: the
    # search pose must leave that path.
    centre_N = refused.search.transform().multiply(np.asarray(obj.p_OCm))
    path = SweptPath(centre_N - [0.0, 0.05, 0.0], centre_N + [0.0, 0.05, 0.0],
                     hand.FINGERTIP_RADIUS)
    moved, _ = answer((path,))
    assert not moved.valid and moved.search is not None
    shift = np.hypot(moved.search.dx - refused.search.dx, moved.search.dy - refused.search.dy)
    assert shift > 0.02
    # Without a contact the misses alone say where the sphere is not: the search pose is then
    # the least motion that leaves the path clear of it.
    blind, none = answer((path,), np.zeros_like(flags))
    assert not blind.valid and none == () and blind.search is not None
    X_NO = blind.search.transform()
    clearance = obj.signed_distance(X_NO.inverse().multiply(path.samples().T).T)
    assert clearance.min() >= path.radius + CLEARANCE - 1e-4
    # ... and nothing at all (no contact, no path) gives none.
    nothing, _ = answer((), np.zeros_like(flags))
    assert not nothing.valid and nothing.search is None


@pytest.mark.parametrize("silent_for, counted", [(0.05, True), (0.2, False)])
def test_a_touch_reported_within_the_hold_counts_at_the_latch(touched, silent_for, counted):
    """A light touch's flag flickers with the force noise. A finger whose skin last reported
    its touch ``silent_for`` before the request still gives its contact within TOUCH_HOLD, at
    that reading's joint angles and location (the inputs since then are garbage); after it,
    none."""
    scene, estimator, live_context, _, _ = touched
    assert TOUCH_HOLD == pytest.approx(0.1)
    system = ContactPoseEstimator(scene.plant, scene.arm, scene.hand, scene.object_model,
                                  scene.X_WO_nominal)
    context = system.CreateDefaultContext()
    live = {name: np.array(estimator.GetInputPort(name).Eval(live_context))
            for name in ("arm_state", "hand_state", "in_contact", "p_FC", "n_F")}
    for name, value in live.items():
        system.GetInputPort(name).FixValue(context, value)
    n_arm, n_hand = scene.plant.num_positions(scene.arm), scene.plant.num_positions(scene.hand)
    reading = [TouchReading(0.1, live["arm_state"][:n_arm], live["hand_state"][:n_hand], p, n)
               if flag else None for flag, p, n in zip(live["in_contact"],
                                                       live["p_FC"].reshape(-1, 3),
                                                       live["n_F"].reshape(-1, 3))]
    expected = world_contacts(RobotKinematics(scene.plant, scene.arm, scene.hand), reading)
    assert len(expected) >= 3
    system.GetInputPort("request").FixValue(context, AbstractValue.Make(EstimateRequest()))
    simulator = Simulator(system, context)
    simulator.AdvanceTo(0.1)  # touches reported up to 0.1 s
    system.GetInputPort("in_contact").FixValue(context, np.zeros_like(live["in_contact"]))
    system.GetInputPort("hand_state").FixValue(context, live["hand_state"] + 0.1)
    system.GetInputPort("p_FC").FixValue(context, np.zeros_like(live["p_FC"]))
    simulator.AdvanceTo(0.1 + silent_for - 0.005)
    system.GetInputPort("request").FixValue(context, AbstractValue.Make(EstimateRequest(1)))
    simulator.AdvanceTo(0.1 + silent_for + 0.001)  # the update at 0.1 + silent_for latches
    contacts = context.get_abstract_state(0).get_value().contacts
    if not counted:
        assert contacts == ()
        return
    assert [c.finger for c in contacts] == [c.finger for c in expected]
    for got, want in zip(contacts, expected):
        assert np.allclose(got.point, want.point, atol=1e-12)
        assert np.allclose(got.normal, want.normal, atol=1e-12)


def test_bad_encoder_noise_is_rejected():
    with pytest.raises(ValueError, match="sigma"):
        EncoderNoise(sigma=-0.1)
