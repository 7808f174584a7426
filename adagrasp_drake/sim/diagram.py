"""The grasp trial's diagram: plant, controllers, tactile sensor, estimator, supervisor, loggers.

``build_grasp_diagram(scenario)`` wires, in one ``DiagramBuilder``:

* the arm-hand-table-object ``MultibodyPlant`` (hydroelastic contact) with gravity feed-forward;
* ``ArmController``: the arm's joint trajectories into its position loop;
* ``TactileSensor`` on the five fingertips;
* ``HybridFingerController``: the fingers' impedance/force control (``impedance_only`` under the
  ``impedance`` strategy);
* ``ContactPoseEstimator`` (fed by joint and tactile measurements only);
* ``GraspSupervisor``: the phases, commanding the other systems;
* ``contact_truth``: a second ``TactileSensor``, without noise, faults or the scenario's
  threshold, sampled at the loggers' rate and connected to nothing but them: the plant's true
  fingertip and palm contacts, which only the judge reads;
* ``VectorLogSink`` s of the signals a trial is judged and plotted by;
* on request, Meshcat.

The strategies share this one stack; a baseline only switches parts off. The scenario's faults
change the simulated hardware and object only: the plant's object is the model's real twin
(mass and friction scaled, :func:`~adagrasp_drake.sim.scene.real_object`), dead sensors read zero
in the tactile sensor, and a ``stuck_actuators`` system between the finger controller and the
plant holds stuck fingers' joints at the open hand. The strategy's systems are built from the
nominal object and are not told.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, VectorLogSink

from adagrasp_drake.robot import hand
from adagrasp_drake.robot.arm_ik import ArmIKError, palm_reachability
from adagrasp_drake.grasp.compensation import rule_for
from adagrasp_drake.control.grasp_actions import GraspActions
from adagrasp_drake.grasp.planning import GraspPlan, plan_grasp, planned_grasp
from adagrasp_drake.objects.pose import PoseError
from adagrasp_drake.sim.actuation import (
    add_gravity_feedforward,
    add_stuck_actuators,
    set_default_joint_positions,
)
from adagrasp_drake.sim.scenario import Scenario
from adagrasp_drake.sim.scene import Scene, add_scene
from adagrasp_drake.robot.joints import ARM_JOINTS
from adagrasp_drake.systems.arm_controller import ArmController
from adagrasp_drake.systems.finger_controller import (
    HybridFingerController,
    connect_finger_controller,
)
from adagrasp_drake.systems.pose_estimator import ContactPoseEstimator, EncoderNoise
from adagrasp_drake.control.grasp_sequence import Strategy, initial_memory
from adagrasp_drake.systems.supervisor import GraspSupervisor
from adagrasp_drake.systems.tactile import TactileNoise, TactileSensor, connect_tactile_sensor
from adagrasp_drake.sim.visualization import Visualization, add_visualization

LOG_PERIOD = 0.01
"""Sample period of the trial's loggers, s."""
TRUE_CONTACT_SIGNALS = ("in_contact", "p_FC", "n_F", "hand_object_force")
"""The ``contact_truth`` outputs logged, each as ``true_{name}``."""
SUPERVISOR_PERIOD = 0.01
ARM_PERIOD = 0.01
ESTIMATOR_PERIOD = 0.01


@dataclass
class GraspDiagram:
    """What :func:`build_grasp_diagram` built, with handles on its systems and loggers."""

    scenario: Scenario
    diagram: Diagram
    scene: Scene
    plan: GraspPlan
    actions: GraspActions
    arm_controller: ArmController
    sensor: TactileSensor
    controller: HybridFingerController
    estimator: ContactPoseEstimator
    supervisor: GraspSupervisor
    logs: dict[str, VectorLogSink]
    visualization: Visualization | None = None


REACH_MARGIN = 0.020
"""How far (m) along ±x and ±y of the world an arm compensation must be able to move the planned
palm pose: the shifts the adaptive strategy is meant for."""


def scene_reachability(scene: Scene, approach_height: float):
    """:func:`palm_reachability` of the scene's arm for its nominal object pose, ``approach_height``
    (m) above it and shifted by :data:`REACH_MARGIN`: the palm poses a trial there can use."""
    return palm_reachability(scene.plant, scene.plant.CreateDefaultContext(), scene.X_WO_nominal,
                             approach_height=approach_height, margin=REACH_MARGIN)


def default_reachability(name: str):
    """:func:`scene_reachability` of the default scenario's scene for the object ``name``: the
    palm poses the arm reaches there (``adagrasp plans`` ships only such plans, so that the
    maps and a trial at the default placement use the same plan)."""
    scenario = Scenario(object=name).validate()
    scene = add_scene(DiagramBuilder(), scenario.scene_config())
    return scene_reachability(scene, scenario.sequence.approach_height_mm / 1000.0)


def grasp_plan_for(scene: Scene, approach_height: float) -> GraspPlan:
    """The object's shipped plan, if the arm reaches its palm pose in the scene
    (:func:`scene_reachability`); else the best plan the arm reaches so. Raises ValueError when
    there is none."""
    layout = scene.config.layout
    key = (scene.object_model.name, tuple(layout.table_xyz_mm), tuple(layout.object_xy_mm),
           float(layout.object_yaw_deg), float(approach_height))
    if key not in _PLANS_FOR_PLACEMENT:
        plan = planned_grasp(scene.object_model.name)
        reachable = scene_reachability(scene, approach_height)
        if not reachable(plan.X_OP):
            plan = plan_grasp(scene.object_model, palm_reachable=reachable)
        _PLANS_FOR_PLACEMENT[key] = plan
    return _PLANS_FOR_PLACEMENT[key]


_PLANS_FOR_PLACEMENT: dict[tuple, GraspPlan] = {}
"""The plan used by (object, table, object placement, approach height), chosen once per process
(the arm's inverse kinematics decide it)."""


def build_grasp_diagram(scenario: Scenario, *, meshcat=None) -> GraspDiagram:
    """The grasp trial of ``scenario`` as a Drake diagram (see the module docstring).

    ``meshcat`` (a :class:`pydrake.geometry.Meshcat`) adds the illustration and contact-force
    visualizers. Raises ValueError for an invalid scenario or an object the arm cannot grasp here.
    """
    scenario.validate()
    builder = DiagramBuilder()
    faults = scenario.faults
    scene = add_scene(builder, scenario.scene_config(), mass_scale=faults.mass_scale,
                      friction_scale=faults.friction_scale)
    plant = scene.plant
    obj = scene.object_model
    plan = grasp_plan_for(scene, scenario.sequence.approach_height_mm / 1000.0)
    c = scenario.controller
    actions = GraspActions(plant, obj, plan, scene.X_WO_nominal,
                           c.approach(scenario.tactile.held_force_floor()),
                           together=Strategy.named(scenario.strategy).coordinated)
    sequence = scenario.sequence
    try:
        start = actions.start_arm(sequence.approach_height_mm / 1000.0)
        q_start = start.waypoints[0]
        approach = actions.move(q_start, actions.palm_pose(PoseError()),
                                sequence.palm_speed_mm_s / 1000.0)
    except ArmIKError as error:
        raise ValueError(f"object {obj.name}: the arm cannot bring the hand to the planned "
                         f"pre-grasp pose here: {error}") from None
    open_hand = actions.open_hand()
    set_default_joint_positions(plant, open_hand)
    set_default_joint_positions(plant, dict(zip(ARM_JOINTS, map(float, q_start))))
    add_gravity_feedforward(builder, scene)

    arm_controller = builder.AddNamedSystem("arm_controller",
                                            ArmController(q_start, period=ARM_PERIOD))
    builder.Connect(arm_controller.GetOutputPort("desired_state"),
                    plant.get_desired_state_input_port(scene.arm))

    t = scenario.tactile
    sensor = builder.AddNamedSystem("tactile_sensor", TactileSensor(
        plant, scene.scene_graph, [scene.object_body], period=t.period_s,
        noise=TactileNoise(*t.sigmas()[:2], scenario.seed),
        on_threshold=t.threshold(), dead_fingers=faults.dead_sensor_fingers))
    connect_tactile_sensor(builder, plant, sensor)
    truth = builder.AddNamedSystem("contact_truth", TactileSensor(
        plant, scene.scene_graph, [scene.object_body], period=LOG_PERIOD))
    connect_tactile_sensor(builder, plant, truth)

    strategy = Strategy.named(scenario.strategy)
    # With force noise the controller declares no touch the sensor would not report.
    touch_floor = t.threshold() if t.sigmas()[1] else 0.0
    controller = builder.AddNamedSystem("finger_controller", HybridFingerController(
        plant, scene.hand, period=c.period_s, gains=c.gains(touch_floor),
        impedance_only=not strategy.coordinated))
    stuck = {joint: open_hand[joint] for finger in faults.stuck_fingers
             for joint in hand.FingerNames(finger).actuated_joints}
    connect_finger_controller(builder, plant, scene.hand, controller, sensor,
                              add_stuck_actuators(builder, plant, scene.hand, stuck)
                              if stuck else None)

    estimator = builder.AddNamedSystem("pose_estimator", ContactPoseEstimator(
        plant, scene.arm, scene.hand, obj, scene.X_WO_nominal, period=ESTIMATOR_PERIOD,
        encoder_noise=EncoderNoise(t.sigmas()[2], scenario.seed)))
    builder.Connect(plant.get_state_output_port(scene.arm), estimator.GetInputPort("arm_state"))
    builder.Connect(plant.get_state_output_port(scene.hand), estimator.GetInputPort("hand_state"))
    for name in ("in_contact", "p_FC", "n_F"):
        builder.Connect(sensor.GetOutputPort(name), estimator.GetInputPort(name))

    supervisor = builder.AddNamedSystem("supervisor", GraspSupervisor(
        actions, initial_memory(actions, approach), strategy, sequence,
        rule_for(obj.name), period=SUPERVISOR_PERIOD))
    builder.Connect(plant.get_state_output_port(scene.arm), supervisor.GetInputPort("arm_state"))
    for name in ("done", "goal_id"):
        builder.Connect(arm_controller.GetOutputPort(name),
                        supervisor.GetInputPort(f"arm_{name}"))
    for name in ("state_function", "p_BC_commanded", "tracking_error"):
        builder.Connect(controller.GetOutputPort(name), supervisor.GetInputPort(name))
    builder.Connect(sensor.GetOutputPort("in_contact"), supervisor.GetInputPort("in_contact"))
    builder.Connect(estimator.GetOutputPort("estimate"), supervisor.GetInputPort("estimate"))
    builder.Connect(estimator.GetOutputPort("served_request"),
                    supervisor.GetInputPort("served_request"))
    builder.Connect(supervisor.GetOutputPort("hand_command"), controller.GetInputPort("command"))
    builder.Connect(supervisor.GetOutputPort("arm_goal"), arm_controller.GetInputPort("goal"))
    builder.Connect(supervisor.GetOutputPort("estimate_request"),
                    estimator.GetInputPort("request"))

    logs = {
        "object_state": LogVectorOutput(plant.get_state_output_port(scene.object_instance),
                                        builder, LOG_PERIOD),
        "arm_state": LogVectorOutput(plant.get_state_output_port(scene.arm), builder, LOG_PERIOD),
        "hand_state": LogVectorOutput(plant.get_state_output_port(scene.hand), builder,
                                      LOG_PERIOD),
        "phase": LogVectorOutput(supervisor.GetOutputPort("phase"), builder, LOG_PERIOD),
        "state_function": LogVectorOutput(controller.GetOutputPort("state_function"), builder,
                                          LOG_PERIOD),
        "p_BC_commanded": LogVectorOutput(controller.GetOutputPort("p_BC_commanded"), builder,
                                          LOG_PERIOD),
    }
    for name in ("in_contact", "normal_force", "p_FC", "n_F", "hand_object_force"):
        logs[name] = LogVectorOutput(sensor.GetOutputPort(name), builder, LOG_PERIOD)
    for name in TRUE_CONTACT_SIGNALS:
        logs[f"true_{name}"] = LogVectorOutput(truth.GetOutputPort(name), builder, LOG_PERIOD)
    for name, log in logs.items():
        log.set_name(f"log_{name}")

    visualization = (add_visualization(builder, scene, meshcat,
                                       controller.GetOutputPort("state_function"))
                     if meshcat is not None else None)
    diagram = builder.Build()
    diagram.set_name("adaptive_grasp")
    return GraspDiagram(scenario, diagram, scene, plan, actions, arm_controller, sensor,
                        controller, estimator, supervisor, logs, visualization)


GRAPH_SCENARIO = Scenario()
"""The scenario whose diagram ``adagrasp diagram`` draws (the systems are the same for all)."""


def graph_text(scenario: Scenario = GRAPH_SCENARIO) -> str:
    """The diagram's system graph in Graphviz DOT from ``GetGraphvizString`` (one level of
    subsystems, so the plant's internals stay folded), made canonical: Drake's node ids (which
    count the systems a process has made) become the systems' names, and the edges are sorted
    (Drake lists them in hash order)."""
    diagram = build_grasp_diagram(scenario).diagram
    text = diagram.GetGraphvizString(max_depth=1)
    names = dict(re.findall(r"\bs(\d+) \[[^\]]*?name=(\S+)", text, flags=re.S))
    own = re.match(r"digraph _(\d+)", text).group(1)

    def rename(match):
        return "s_" + re.sub(r"\W", "_", names.get(match.group(1), match.group(1)))

    lines = [re.sub(r"\bs(\d+)\b", rename, line) for line in text.splitlines()]
    lines = [line.replace(f"_{own}", "_diagram").replace(f"cluster{own}", "cluster_diagram_")
             for line in lines]
    edges = sorted(line for line in lines if "->" in line)
    others = [line for line in lines if "->" not in line]
    closing = len(others) - others[::-1].index("}")  # the edges go before the last brace
    return "\n".join(others[:closing - 1] + edges + others[closing - 1:]) + "\n"


def write_graph(path) -> None:
    """Write :func:`graph_text` to ``path`` (the committed copy is
    ``diagrams/grasp_diagram.dot``)."""
    Path(path).write_text(graph_text())
