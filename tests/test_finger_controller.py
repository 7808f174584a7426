"""HybridFingerController: FixValue unit behaviour, and one finger reaching, touching and holding a
force in real simulations with hydroelastic contact (free space, a welded block, free objects)."""

from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.geometry import ProximityProperties, RoleAssign
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import VectorLogSink

from adagrasp_drake import objects

from adagrasp_drake.objects import materials

from adagrasp_drake.robot.approach import FingerApproach
from adagrasp_drake.robot import hand
from adagrasp_drake.control.finger_control import (CONTACT, FREE, GRASP, MISSED, ControlGains,
                                           FingerCommand, default_contact_force)
from adagrasp_drake.robot.finger_kinematics import FINGER
from adagrasp_drake.paths import make_parser
from adagrasp_drake.sim.actuation import add_gravity_feedforward, set_default_joint_positions
from adagrasp_drake.robot.joints import actuated_joint_names
from adagrasp_drake.control.messages import HandCommand
from adagrasp_drake.systems.finger_controller import (HybridFingerController,
                                                      connect_finger_controller)
from adagrasp_drake.systems.tactile import TactileSensor, connect_tactile_sensor

FINGER_NAME = "little"
"""The pressing finger: on the side away from the thumb, so objects beside it touch nothing else."""
Q_START = np.array([0.0, 0.0, 1.0])
"""Its start angles (rad): the tip hooks forward and can move 40 mm along +x_B."""
D_B = np.array([1.0, 0.0, 0.0])
"""Push direction in the finger base frame (= +x_W with the palm turned fingers-down)."""
OTHERS_Q = {"thumb": (0.0, 0.6, 0.6), "index": (0.0, 0.0, 1.1), "middle": (0.0, 0.0, 1.1),
            "ring": (0.0, 0.0, 1.1)}
GAP = 0.003
"""Distance from the start of the contact point's line to the expected contact E (m)."""
SPEED = 0.004
"""Approach speed (m/s) of the tests here that characterise the controller (the speed its gains
were tuned at); the free objects are touched at the trials' default, ``TRIAL_SPEED``."""
TRIAL_SPEED = FingerApproach.approach_speed
"""The trials' approach speed (m/s)."""
OVERTRAVEL = 0.01
PERIOD = 0.002
"""Controller and tactile period (s)."""

BOX_SDF = """<?xml version="1.0"?>
<sdf version="1.9" xmlns:drake="http://drake.mit.edu"><model name="wall"><link name="wall">
<inertial><mass>0.2</mass><inertia><ixx>1e-4</ixx><iyy>1e-4</iyy><izz>1e-4</izz></inertia></inertial>
<collision name="c"><geometry><box><size>0.04 0.04 0.04</size></box></geometry>
<drake:proximity_properties><drake:rigid_hydroelastic/><drake:mu_dynamic>1</drake:mu_dynamic>
<drake:mu_static>1</drake:mu_static></drake:proximity_properties></collision></link></model></sdf>"""


def _frame_with_x(x_W) -> RotationMatrix:
    x = np.asarray(x_W, float) / np.linalg.norm(x_W)
    a = np.array([0.0, 0.0, 1.0]) if abs(x[2]) < 0.9 else np.array([0.0, 1.0, 0.0])
    y = np.cross(a, x) / np.linalg.norm(np.cross(a, x))
    return RotationMatrix(np.column_stack([x, y, np.cross(x, y)]))


@dataclass
class Run:
    """What a simulation test reads: logs (times, data) and the command's geometry in B."""

    t: np.ndarray
    s: np.ndarray
    force: np.ndarray
    x_c: np.ndarray
    tip: np.ndarray
    object_xyz: np.ndarray | None
    cmd: FingerCommand
    X_WB: RigidTransform
    gains: ControlGains


def _simulate(*, contact_height: float, duration: float, wall: bool = False, obj=None,
              shift: float = 0.0, contact_force: float = 0.1, d_B=D_B,
              impedance_only: bool = False, gap: float = GAP, grasp_force: float = 0.0,
              grasp_at: float | None = None, speed: float = SPEED) -> Run:
    """The hand welded fingers-down over a table; the little finger reaches along ``d_B`` from
    ``Q_START`` towards E = start + ``gap`` (contact point line) at ``speed`` (m/s).
    ``wall``: a welded box whose face is at E; ``obj``: that catalog object free on the table,
    its face ``shift`` before E. At ``grasp_at`` (s) the command becomes a grasp with
    ``grasp_force``."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=0.001, discrete_contact_approximation="sap"), builder)
    parser = make_parser(plant)
    hand_model = parser.AddModels(url="package://adagrasp_models/hand/hand.sdf")[0]
    I_tip = FINGER.forward(Q_START)
    depth = -(RotationMatrix.MakeXRotation(np.pi).multiply(
        hand.FINGER_BASES[FINGER_NAME].multiply(I_tip)))[2]
    X_WP = RigidTransform(RotationMatrix.MakeXRotation(np.pi), [0, 0, contact_height + depth])
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("palm_flange"), X_WP)
    X_WB = X_WP.multiply(hand.FINGER_BASES[FINGER_NAME])
    I = I_tip + hand.FINGERTIP_RADIUS * np.asarray(d_B)
    E = I + gap * np.asarray(d_B)
    d_W = X_WB.rotation().multiply(d_B)
    E_W = X_WB.multiply(E)
    bodies = []
    object_model = None
    if wall:
        wall_model = parser.AddModelsFromString(BOX_SDF, "sdf")[0]
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("wall", wall_model),
                         RigidTransform(_frame_with_x(d_W), E_W + 0.02 * d_W))
        bodies = [plant.GetBodyByName("wall")]
    if obj is not None:
        table = parser.AddModels(url="package://adagrasp_models/table/table.sdf")[0]
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("table_top", table))
        object_model = parser.AddModels(url=f"package://adagrasp_models/objects/{obj.name}.sdf")[0]
    plant.Finalize()
    if obj is not None:
        inspector = scene_graph.model_inspector()
        mu = materials.table_geometry_friction(obj)
        for geometry in plant.GetCollisionGeometriesForBody(plant.GetBodyByName("table")):
            props = ProximityProperties(inspector.GetProximityProperties(geometry))
            props.UpdateProperty("material", "coulomb_friction", CoulombFriction(mu, mu))
            scene_graph.AssignRole(plant.get_source_id(), geometry, props, RoleAssign.kReplace)
        body = plant.get_body(plant.GetBodyIndices(object_model)[0])
        # Footprint half-width along x_W: the block and cuboid have their short side along x.
        yaw = 0.0
        half = 0.0155 if obj.name.startswith("block") else (0.02 if obj.name.startswith("cuboid")
                                                              else obj.radius)
        face = E_W - shift * d_W
        plant.SetDefaultFloatingBaseBodyPose(
            body, RigidTransform(RotationMatrix.MakeZRotation(yaw), [face[0] + half, face[1], 0.0]))
        bodies = [body]
    positions = {}
    for f, q in {**OTHERS_Q, FINGER_NAME: tuple(Q_START)}.items():
        positions.update(dict(zip(hand.FingerNames(f).actuated_joints, q)))
    set_default_joint_positions(plant, positions)
    add_gravity_feedforward(builder, SimpleNamespace(plant=plant))
    sensor = builder.AddSystem(TactileSensor(plant, scene_graph, bodies, period=PERIOD))
    connect_tactile_sensor(builder, plant, sensor)
    gains = ControlGains()
    controller = builder.AddSystem(HybridFingerController(plant, hand_model, period=PERIOD,
                                                          gains=gains,
                                                          impedance_only=impedance_only))
    connect_finger_controller(builder, plant, hand_model, controller, sensor)
    cmd = FingerCommand("reach", E=E, d=d_B, I=I, contact_force=contact_force, speed=speed,
                        overtravel=OVERTRAVEL)
    i = hand.FINGERS.index(FINGER_NAME)
    ports = {"s": controller.GetOutputPort("state_function"),
             "force": sensor.GetOutputPort("normal_force"),
             "x_c": controller.GetOutputPort("p_BC_commanded"),
             "hand": plant.get_state_output_port(hand_model)}
    if object_model is not None:
        ports["object"] = plant.get_state_output_port(object_model)
    logs = {}
    for name, port in ports.items():
        logs[name] = builder.AddSystem(VectorLogSink(port.size(), publish_period=0.001))
        builder.Connect(port, logs[name].get_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_context()
    command_port = controller.GetInputPort("command")
    controller_context = controller.GetMyMutableContextFromRoot(context)
    command_port.FixValue(controller_context, AbstractValue.Make(HandCommand({FINGER_NAME: cmd})))
    if grasp_at is not None:
        simulator.AdvanceTo(grasp_at)
        grasp = FingerCommand("grasp", E=E, d=d_B, I=I, contact_force=contact_force,
                              grasp_force=grasp_force, speed=speed, overtravel=OVERTRAVEL)
        command_port.FixValue(controller_context,
                              AbstractValue.Make(HandCommand({FINGER_NAME: grasp})))
    simulator.AdvanceTo(duration)
    got = {name: log.FindLog(context) for name, log in logs.items()}
    model_positions = list(plant.GetPositionsFromArray(
        hand_model, np.arange(plant.num_positions(), dtype=float)).astype(int))
    q_index = [model_positions.index(plant.GetJointByName(j).position_start())
               for j in hand.FingerNames(FINGER_NAME).actuated_joints]
    q = got["hand"].data()[q_index]
    return Run(t=got["s"].sample_times(), s=got["s"].data()[i], force=got["force"].data()[i],
               x_c=got["x_c"].data()[3 * i:3 * i + 3].T,
               tip=np.array([FINGER.forward(qk) for qk in q.T]),
               object_xyz=got["object"].data()[4:7].T if "object" in got else None,
               cmd=cmd, X_WB=X_WB, gains=gains)


# --- FixValue: the system's ports, layout and switching, no simulation ---------------------------


@pytest.fixture(scope="module")
def fixed(hand_plant):
    """A controller on the palm-welded hand plant, its context and a helper to run updates."""
    plant, plant_context = hand_plant
    hand_model = plant.GetModelInstanceByName("hand")
    controller = HybridFingerController(plant, hand_model, period=PERIOD)
    q_hand = np.zeros(plant.num_positions(hand_model))
    names = [plant.get_joint(j).name() for j in plant.GetJointIndices(hand_model)
             if plant.get_joint(j).num_positions() == 1]
    model_positions = list(plant.GetPositionsFromArray(
        hand_model, np.arange(plant.num_positions(), dtype=float)).astype(int))
    for f in hand.FINGERS:
        q = Q_START if f == FINGER_NAME else np.array(OTHERS_Q[f])
        joints = hand.FingerNames(f).joints
        for name, value in zip(joints, (*q, q[2])):
            q_hand[model_positions.index(plant.GetJointByName(name).position_start())] = value
    assert len(names) == plant.num_positions(hand_model)

    def make(command, force=0.0):
        context = controller.CreateDefaultContext()
        controller.GetInputPort("hand_state").FixValue(
            context, np.concatenate([q_hand, np.zeros(plant.num_velocities(hand_model))]))
        forces = np.zeros(5)
        forces[hand.FINGERS.index(FINGER_NAME)] = force
        controller.GetInputPort("normal_force").FixValue(context, forces)
        controller.GetInputPort("command").FixValue(context, AbstractValue.Make(command))
        return context

    def update(context, n, force=None, command=None):
        if force is not None:
            forces = np.zeros(5)
            forces[hand.FINGERS.index(FINGER_NAME)] = force
            controller.GetInputPort("normal_force").FixValue(context, forces)
        if command is not None:
            controller.GetInputPort("command").FixValue(context, AbstractValue.Make(command))
        for _ in range(n):
            context.SetDiscreteState(controller.EvalUniquePeriodicDiscreteUpdate(context))
        return context

    actuated = actuated_joint_names(plant, hand_model)
    return SimpleNamespace(controller=controller, make=make, update=update, q_hand=q_hand,
                           actuated=actuated, model_positions=model_positions, plant=plant)


def _line_command(**kw):
    I = FINGER.forward(Q_START) + hand.FINGERTIP_RADIUS * D_B
    return FingerCommand(kw.pop("mode", "reach"), E=I + GAP * D_B, d=D_B, I=I, **kw)


def _outputs(fixed, context):
    c = fixed.controller
    return {n: c.GetOutputPort(n).Eval(context).copy()
            for n in ("desired_state", "state_function", "p_BC_commanded")}


def _finger_q(fixed, desired, finger):
    return np.array([desired[fixed.actuated.index(j)]
                     for j in hand.FingerNames(finger).actuated_joints])


def test_before_the_first_update_the_desired_state_is_the_measured_one(fixed):
    out = _outputs(fixed, fixed.make(HandCommand()))
    assert np.allclose(_finger_q(fixed, out["desired_state"], FINGER_NAME), Q_START)
    assert np.allclose(out["desired_state"][15:], 0.0)
    # exact: the state function holds the int flags FREE/CONTACT/GRASP/MISSED (here all FREE)
    assert np.array_equal(out["state_function"], np.zeros(5))


def test_idle_holds_every_finger_where_it_is(fixed):
    context = fixed.update(fixed.make(HandCommand()), 10)
    out = _outputs(fixed, context)
    for f in hand.FINGERS:
        expected = Q_START if f == FINGER_NAME else np.array(OTHERS_Q[f])
        assert np.allclose(_finger_q(fixed, out["desired_state"], f), expected, atol=1e-9)
    assert np.allclose(out["desired_state"][15:], 0.0)


def test_reach_output_is_on_the_line_and_goes_to_the_right_actuators(fixed):
    cmd = _line_command(speed=0.004)
    context = fixed.update(fixed.make(HandCommand({FINGER_NAME: cmd})), 100)
    out = _outputs(fixed, context)
    i = hand.FINGERS.index(FINGER_NAME)
    p = out["p_BC_commanded"][3 * i:3 * i + 3]
    assert (p - cmd.tip_line[0]) @ D_B == pytest.approx(100 * PERIOD * 0.004, abs=1e-6)
    q_d = _finger_q(fixed, out["desired_state"], FINGER_NAME)
    assert np.allclose(FINGER.forward(q_d), p, atol=1e-9)
    v_d = np.array([out["desired_state"][15 + fixed.actuated.index(j)]
                    for j in hand.FingerNames(FINGER_NAME).actuated_joints])
    assert np.allclose(FINGER.jacobian(q_d) @ v_d, 0.004 * D_B, atol=1e-6)
    assert out["state_function"][i] == FREE


def test_tracking_error_is_the_measured_tip_s_distance_from_the_commanded_one(fixed):
    context = fixed.make(HandCommand())
    # before the first update nothing is commanded
    assert np.array_equal(fixed.controller.GetOutputPort("tracking_error").Eval(context),
                          np.zeros(5))
    cmd = _line_command(speed=0.004)
    context = fixed.update(fixed.make(HandCommand({FINGER_NAME: cmd})), 100)
    i = hand.FINGERS.index(FINGER_NAME)
    lag = fixed.controller.GetOutputPort("tracking_error").Eval(context)
    commanded = _outputs(fixed, context)["p_BC_commanded"][3 * i:3 * i + 3]
    # the fixed hand state has not followed: the lag is the commanded travel
    assert lag[i] == pytest.approx(np.linalg.norm(commanded - FINGER.forward(Q_START)), rel=1e-9)
    assert lag[i] == pytest.approx(100 * PERIOD * 0.004, rel=1e-3)
    others = [k for k in range(5) if k != i]
    assert np.allclose(lag[others], 0.0, atol=1e-12)


def test_debounced_touch_lost_contact_and_grasp_through_the_system(fixed):
    gains = fixed.controller.gains
    cmd = _line_command(contact_force=0.5)
    i = hand.FINGERS.index(FINGER_NAME)
    s = lambda ctx: _outputs(fixed, ctx)["state_function"][i]  # noqa: E731
    context = fixed.update(fixed.make(HandCommand({FINGER_NAME: cmd})), 20)
    fixed.update(context, gains.debounce - 1, force=0.5)
    assert s(context) == FREE
    fixed.update(context, 1)
    assert s(context) == CONTACT
    fixed.update(context, gains.lost_samples - 1, force=0.0)
    assert s(context) == CONTACT
    fixed.update(context, 1)
    assert s(context) == FREE
    fixed.update(context, gains.debounce, force=0.5)
    assert s(context) == CONTACT
    grasp = _line_command(mode="grasp", contact_force=0.5, grasp_force=2.0)
    fixed.update(context, 1, command=HandCommand({FINGER_NAME: grasp}))
    assert s(context) == GRASP
    fixed.update(context, 50, force=0.0)
    assert s(context) == GRASP  # a grasp is left only by a new command


def test_missed_and_impedance_only_through_the_system(fixed, hand_plant):
    cmd = _line_command(speed=0.05, overtravel=0.005)
    i = hand.FINGERS.index(FINGER_NAME)
    context = fixed.update(fixed.make(HandCommand({FINGER_NAME: cmd})), 100)
    assert _outputs(fixed, context)["state_function"][i] == MISSED
    plant, _ = hand_plant
    baseline = HybridFingerController(plant, plant.GetModelInstanceByName("hand"), period=PERIOD,
                                      impedance_only=True)
    ctx = baseline.CreateDefaultContext()
    baseline.GetInputPort("hand_state").FixValue(
        ctx, np.concatenate([fixed.q_hand, np.zeros(len(fixed.q_hand))]))
    baseline.GetInputPort("normal_force").FixValue(ctx, np.full(5, 3.0))
    baseline.GetInputPort("command").FixValue(ctx, AbstractValue.Make(
        HandCommand({FINGER_NAME: cmd})))
    for _ in range(200):
        ctx.SetDiscreteState(baseline.EvalUniquePeriodicDiscreteUpdate(ctx))
        assert baseline.GetOutputPort("state_function").Eval(ctx)[i] == FREE


def test_bad_hand_commands_and_period_are_rejected(hand_plant):
    with pytest.raises(ValueError, match="unknown fingers"):
        HandCommand({"pinky": FingerCommand()})
    with pytest.raises(ValueError, match="FingerCommand"):
        HandCommand({"index": "reach"})
    plant, _ = hand_plant
    with pytest.raises(ValueError, match="period"):
        HybridFingerController(plant, plant.GetModelInstanceByName("hand"), period=0.0)


# --- Simulations: the real plant, hydroelastic contact -----------------------------------------


def _first(mask) -> int:
    return int(np.argmax(mask)) if np.any(mask) else -1


@pytest.fixture(scope="module")
def free_space():
    return _simulate(contact_height=0.1, duration=(GAP + OVERTRAVEL) / SPEED + 0.3)


@pytest.mark.slow
def test_free_space_reach_follows_the_line_within_1_mm_and_ends_within_half_a_mm(free_space):
    r = free_space
    I_c, E_c = r.cmd.tip_line
    end = E_c + r.cmd.overtravel * r.cmd.d
    rel = r.tip - I_c
    off_line = np.linalg.norm(rel - np.outer(rel @ r.cmd.d, r.cmd.d), axis=1)
    print(f"free space: max distance from the line {off_line.max() * 1e3:.3f} mm, "
          f"end error {np.linalg.norm(r.tip[-1] - end) * 1e3:.3f} mm")
    assert off_line.max() < 1e-3
    assert np.linalg.norm(r.tip[-1] - end) < 0.5e-3
    # Nothing on the line: missed once the reference is at the end of the overtravel, not before.
    k = _first(r.s == MISSED)
    assert k >= 0 and r.t[k] == pytest.approx((GAP + OVERTRAVEL) / SPEED, abs=0.01)
    assert np.all(r.s[k:] == MISSED)


@pytest.mark.slow
def test_an_unreachable_line_gives_missed_within_the_overtravel_without_error():
    d_B = np.array([0.0, 0.0, -1.0])  # towards the palm: out of reach 10 mm from the start
    duration = (GAP + OVERTRAVEL) / SPEED
    r = _simulate(contact_height=0.1, duration=duration, d_B=d_B)
    k = _first(r.s == MISSED)
    along_mm = (r.x_c[k] - r.cmd.tip_line[0]) @ d_B * 1e3
    print(f"unreachable: missed after {r.t[k]:.3f} s, {along_mm:.2f} mm along the line")
    assert 0 <= k and r.t[k] < duration
    assert np.all(r.s[k:] == MISSED)
    assert all(FINGER.is_reachable(x) for x in r.x_c)


@pytest.fixture(scope="module", params=[0.1, 0.5, 5.0], ids=lambda f: f"{f}N")
def pressed_wall(request):
    return request.param, _simulate(contact_height=0.1, duration=GAP / SPEED + 1.0, wall=True,
                                    contact_force=request.param)


@pytest.mark.slow
def test_touch_switches_within_debounce_plus_one_periods(pressed_wall):
    F_c, r = pressed_wall
    F_on = r.gains.touch_threshold(F_c)
    k_switch = _first(r.s == CONTACT)
    # The last rise of the measured force above F_on before the switch.
    below = np.nonzero(r.force[:k_switch] < F_on)[0]
    k_on = below[-1] + 1
    delay = r.t[k_switch] - r.t[k_on]
    print(f"F_c {F_c} N: touch at {r.t[k_on]:.3f} s, switch {delay * 1e3:.1f} ms later")
    assert 0 < delay <= (r.gains.debounce + 1) * PERIOD + 1e-9


@pytest.mark.slow
def test_force_overshoot_and_steady_force_at_the_setpoint(pressed_wall):
    F_c, r = pressed_wall
    last = r.t > r.t[-1] - 0.3
    peak, mean, std = r.force.max(), r.force[last].mean(), r.force[last].std()
    print(f"F_c {F_c} N at {SPEED * 1e3:.0f} mm/s: peak {peak:.4f} N ({(peak - F_c) / F_c:+.1%}), "
          f"last 0.3 s mean {mean:.4f} N ({(mean - F_c) / F_c:+.1%}), std {std / F_c:.2%}")
    assert peak - F_c < 0.2 * F_c
    assert mean == pytest.approx(F_c, rel=0.10)
    assert std < 0.05 * F_c
    assert np.all(r.s[_first(r.s == CONTACT):] == CONTACT)


@pytest.mark.slow
def test_the_touch_at_the_trials_approach_speed_overshoots_but_settles_on_the_setpoint():
    """At the trials' speed the touch itself (an impact the controller cannot soften) overshoots
    the smallest setpoint: 0.1 N peaked at 0.31 N at 8 mm/s (0.104 N at 4 mm/s); the force loop
    then holds it as at 4 mm/s."""
    r = _simulate(contact_height=0.1, duration=GAP / TRIAL_SPEED + 1.0, wall=True,
                  contact_force=0.1, speed=TRIAL_SPEED)
    last = r.t > r.t[-1] - 0.3
    peak, mean, std = r.force.max(), r.force[last].mean(), r.force[last].std()
    print(f"F_c 0.1 N at {TRIAL_SPEED * 1e3:.0f} mm/s: peak {peak:.4f} N, last 0.3 s mean "
          f"{mean:.4f} N, std {std / 0.1:.2%}")
    assert 0.1 < peak < 0.5
    assert mean == pytest.approx(0.1, rel=0.10) and std < 0.005
    assert np.all(r.s[_first(r.s == CONTACT):] == CONTACT)


@pytest.mark.slow
def test_grasp_on_a_welded_block_gives_the_grasp_force_from_stiffness():
    grasp_at = GAP / SPEED + 0.4
    r = _simulate(contact_height=0.1, duration=grasp_at + 0.8, wall=True, contact_force=0.2,
                  grasp_force=2.0, grasp_at=grasp_at)
    last = r.t > r.t[-1] - 0.3
    mean = r.force[last].mean()
    print(f"grasp 2 N after contact at 0.2 N: last 0.3 s mean {mean:.3f} N, "
          f"peak {r.force[r.t > grasp_at].max():.3f} N")
    assert np.all(r.s[r.t > grasp_at + PERIOD] == GRASP)
    assert mean == pytest.approx(2.0, rel=0.10)
    assert r.force[last].std() < 0.05 * 2.0


FREE_OBJECTS = {
    # name: contact height (m) above the table; the test states the object's numbers it uses.
    "block_31x62x100": 0.05,
    "cuboid_40x60x200": 0.10,
    "sphere_d72": 0.036,
}
POSE_ERROR = 0.005
"""The object sits this much closer to the finger than planned (m), so that the impedance-only
finger, which goes to the planned point, presses into it."""


@pytest.fixture(scope="module", params=list(FREE_OBJECTS))
def on_table(request):
    obj = objects.get(request.param)
    h = FREE_OBJECTS[request.param]
    F_c = default_contact_force(obj, h, [1.0, 0.0, 0.0])
    gap = POSE_ERROR + 0.003
    duration = (gap - POSE_ERROR) / TRIAL_SPEED + 1.15
    runs = {only: _simulate(contact_height=h, duration=duration, obj=obj, shift=POSE_ERROR,
                            contact_force=F_c, gap=gap, impedance_only=only, speed=TRIAL_SPEED)
            for only in (False, True)}
    return obj, h, F_c, runs


def _moved_after_touch(r, F_on):
    """Largest displacement (m) of the object's origin in the 1 s after the first touch."""
    k = _first(r.force >= F_on)
    hold = (r.t >= r.t[k]) & (r.t <= r.t[k] + 1.0)
    return float(np.max(np.linalg.norm(r.object_xyz[hold] - r.object_xyz[k], axis=1))), r.t[k]


@pytest.mark.slow
def test_holding_the_default_contact_force_barely_moves_free_objects(on_table):
    obj, h, F_c, runs = on_table
    F_on = runs[False].gains.touch_threshold(F_c)
    hybrid, t_touch = _moved_after_touch(runs[False], F_on)
    baseline, _ = _moved_after_touch(runs[True], F_on)
    last = runs[False].t > runs[False].t[-1] - 0.3
    print(f"{obj.name}: m {obj.mass:.4f} kg, mu table {obj.friction_table}, fingertip "
          f"{obj.friction_fingertip}, contact height {h * 1e3:.0f} mm, approach "
          f"{TRIAL_SPEED * 1e3:.0f} mm/s, F_c {F_c:.3f} N (held "
          f"{runs[False].force[last].mean():.3f} N); moved in 1 s from touch: hybrid "
          f"{hybrid * 1e3:.4f} mm, impedance only {baseline * 1e3:.4f} mm")
    limit = 3e-3 if obj.rotating else 0.2e-3
    assert hybrid < limit
    assert np.all(runs[False].s[_first(runs[False].s == CONTACT):] == CONTACT)
    assert runs[False].t[-1] >= t_touch + 1.0
    assert np.all(runs[True].s == FREE)
    # The sphere rolls a little under the touch's transient whatever the strategy (at 8 mm/s
    # the hybrid finger moved it 0.057 mm, the impedance one 0.16 mm; at 4 mm/s 0.015 and
    # 0.09 mm); the blocks the impedance finger pushes 80-2500 times further.
    assert baseline > (2 if obj.rotating else 20) * hybrid and baseline > 0.05e-3


@pytest.mark.slow
def test_the_four_times_stiffer_thumb_holds_the_contact_force_too(monkeypatch):
    """The force loop divides by each finger's own compliance, so the thumb needs no retuning."""
    import sys

    module = sys.modules[__name__]
    monkeypatch.setattr(module, "FINGER_NAME", "thumb")
    monkeypatch.setattr(module, "OTHERS_Q", {f: (0.0, 0.0, 1.1) for f in hand.FINGERS[1:]})
    r = _simulate(contact_height=0.1, duration=GAP / SPEED + 1.0, wall=True, contact_force=0.5)
    last = r.t > r.t[-1] - 0.3
    peak, mean, std = r.force.max(), r.force[last].mean(), r.force[last].std()
    print(f"thumb, F_c 0.5 N: peak {peak:.4f} N, last 0.3 s mean {mean:.4f} N, std {std / 0.5:.2%}")
    assert peak - 0.5 < 0.1 and mean == pytest.approx(0.5, rel=0.10) and std < 0.025
    assert np.all(r.s[_first(r.s == CONTACT):] == CONTACT)
