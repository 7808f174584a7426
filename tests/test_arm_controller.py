"""Arm motions: trajectories at rest at their ends, and the ArmController driving the real arm."""

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, EventStatus
from pydrake.systems.primitives import ConstantVectorSource

from adagrasp_drake.robot.arm_ik import palm_over_object, solve_palm_pose
from adagrasp_drake.robot.arm_motion import (
    MAX_JOINT_SPEED,
    joint_trajectory,
    straight_palm_waypoints,
)
from adagrasp_drake.sim.actuation import (
    add_gravity_feedforward,
    desired_state,
    set_default_joint_positions,
)
from adagrasp_drake.sim.scene import SceneConfig, add_scene
from adagrasp_drake.robot.joints import ARM_JOINTS
from adagrasp_drake.sim.show import open_hand_positions
from adagrasp_drake.control.messages import ArmGoal
from adagrasp_drake.systems.arm_controller import ArmController


def test_a_trajectory_passes_its_waypoints_at_rest_at_both_ends_below_the_speed_limit():
    rng = np.random.default_rng(5)
    waypoints = np.cumsum(rng.uniform(-0.3, 0.3, (4, 7)), axis=0)
    trajectory = joint_trajectory(waypoints, 2.0)
    assert trajectory.start_time() == 2.0  # exact: the given start, stored as a break
    for t, q in zip(trajectory.get_segment_times(), waypoints):
        assert trajectory.value(t).reshape(-1) == pytest.approx(q, abs=1e-12)
    for t in (trajectory.start_time(), trajectory.end_time()):
        assert np.max(np.abs(trajectory.EvalDerivative(t, 1))) < 1e-12
    times = np.linspace(trajectory.start_time(), trajectory.end_time(), 2000)
    speeds = np.array([np.abs(trajectory.EvalDerivative(t, 1)).max() for t in times])
    assert speeds.max() <= MAX_JOINT_SPEED * 1.25
    two = joint_trajectory(waypoints[:2], 0.0)
    peak = max(np.abs(two.EvalDerivative(t, 1)).max() for t in np.linspace(0, two.end_time(), 500))
    assert two.end_time() > 0.2 and peak == pytest.approx(MAX_JOINT_SPEED, rel=1e-3)


def test_bad_waypoints_are_rejected():
    with pytest.raises(ValueError, match="waypoints"):
        joint_trajectory(np.zeros((1, 7)), 0.0)
    with pytest.raises(ValueError, match="waypoints"):
        ArmGoal(1, np.full((2, 7), np.nan))


def test_controller_holds_until_a_new_goal_then_moves_to_it_once():
    q0 = np.zeros(7)
    controller = ArmController(q0, period=0.01)
    context = controller.CreateDefaultContext()
    port = controller.GetInputPort("goal")
    port.FixValue(context, AbstractValue.Make(ArmGoal()))
    simulator = Simulator(controller, context)
    simulator.AdvanceTo(0.05)
    # exact zeros: the held q_initial and the velocity the controller assigns when not moving
    assert not controller.GetOutputPort("desired_state").Eval(context).any()
    assert controller.GetOutputPort("done").Eval(context)[0] == 1.0
    goal = np.full(7, 0.2)
    port.FixValue(context, AbstractValue.Make(ArmGoal(1, goal[None])))
    simulator.AdvanceTo(0.2)
    x = controller.GetOutputPort("desired_state").Eval(context)
    assert 0.0 < x[0] < 0.2 and x[7] > 0.0  # on its way, moving
    assert controller.GetOutputPort("done").Eval(context)[0] == 0.0
    simulator.AdvanceTo(1.5)
    x = controller.GetOutputPort("desired_state").Eval(context)
    assert x[:7] == pytest.approx(goal) and not x[7:].any()
    assert controller.GetOutputPort("done").Eval(context)[0] == 1.0
    simulator.AdvanceTo(2.0)  # the same goal again does not restart the motion
    assert controller.GetOutputPort("done").Eval(context)[0] == 1.0


@pytest.mark.slow
def test_the_arm_lifts_the_palm_100_mm_on_a_straight_line():
    builder = DiagramBuilder()
    scene = add_scene(builder, SceneConfig(object="sphere_d72"))
    plant = scene.plant
    fingers = open_hand_positions()
    set_default_joint_positions(plant, fingers)
    X_start = palm_over_object(scene.X_WO_nominal, scene.object_model.height)
    q_start = solve_palm_pose(plant, plant.CreateDefaultContext(), X_start)
    set_default_joint_positions(plant, q_start)
    add_gravity_feedforward(builder, scene)
    hand = builder.AddSystem(ConstantVectorSource(desired_state(plant, scene.hand, fingers)))
    builder.Connect(hand.get_output_port(), plant.get_desired_state_input_port(scene.hand))
    controller = builder.AddSystem(ArmController([q_start[n] for n in ARM_JOINTS]))
    builder.Connect(controller.GetOutputPort("desired_state"),
                    plant.get_desired_state_input_port(scene.arm))
    diagram = builder.Build()

    X_goal = RigidTransform(X_start.rotation(), X_start.translation() + [0.0, 0.0, 0.1])
    waypoints = straight_palm_waypoints(plant, plant.CreateDefaultContext(), q_start, X_goal)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    controller.GetInputPort("goal").FixValue(
        controller.GetMyMutableContextFromRoot(context), AbstractValue.Make(ArmGoal(1, waypoints)))
    plant_context = plant.GetMyContextFromRoot(context)
    palm = plant.GetFrameByName("palm_flange")
    off_line = []

    def monitor(c):
        p = palm.CalcPoseInWorld(plant_context).translation() - X_start.translation()
        off_line.append(np.linalg.norm(p[:2]))
        return EventStatus.Succeeded()

    simulator.set_monitor(monitor)
    simulator.AdvanceTo(0.05)
    end = controller.GetOutputPort("done")
    assert end.Eval(controller.GetMyContextFromRoot(context))[0] == 0.0
    simulator.AdvanceTo(3.0)
    assert end.Eval(controller.GetMyContextFromRoot(context))[0] == 1.0
    X = palm.CalcPoseInWorld(plant_context)
    assert np.linalg.norm(X.translation() - X_goal.translation()) < 1e-3
    assert X.rotation().InvertAndCompose(X_goal.rotation()).ToAngleAxis().angle() < 2e-3
    assert max(off_line) < 2e-3
