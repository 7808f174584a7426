"""The robot's inner loops: gravity feed-forward and commanded joint positions.

The arm's and the hand's actuators carry Drake's implicit PD gains (the position loop); their
desired state comes through ``plant.get_desired_state_input_port(model)``. On top of PD, each
actuator receives the torque that balances gravity at the measured configuration, so the robot holds
a commanded pose from the first instant instead of sagging until the PD error builds up. A stuck
actuator (an injected fault) sits in the same path: its position loop keeps its joint where it
started, whatever the controller asks.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import DiagramBuilder, InputPort
from pydrake.systems.primitives import AffineSystem, ConstantVectorSource, MatrixGain

from adagrasp_drake.robot import hand
from adagrasp_drake.sim.scene import Scene
from adagrasp_drake.robot.joints import actuated_joint_names


def coupled_joints(plant: MultibodyPlant) -> dict[str, str]:
    """Follower joint name -> master joint name, for every finger's distal/middle pair."""
    return {
        hand.FingerNames(f).joints[3]: hand.FingerNames(f).joints[2]
        for f in hand.FINGERS
        if plant.HasJointNamed(hand.FingerNames(f).joints[3])
    }


def gravity_feedforward_matrix(plant: MultibodyPlant) -> np.ndarray:
    """``P`` (actuators x nv): actuator feed-forward = ``P`` · generalized gravity compensation.

    Each actuator takes the compensation of its own joint; a master joint also takes that of the
    joint coupled to it 1:1 (the coupler transmits the follower's load to the master's motor).
    """
    P = np.zeros((plant.num_actuators(), plant.num_velocities()))
    followers = {master: follower for follower, master in coupled_joints(plant).items()}
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        row = int(actuator.input_start())
        joint = actuator.joint()
        P[row, joint.velocity_start()] = 1.0
        if joint.name() in followers:
            P[row, plant.GetJointByName(followers[joint.name()]).velocity_start()] = 1.0
    return P


def add_gravity_feedforward(builder: DiagramBuilder, scene: Scene) -> None:
    """Feed every actuator the torque that holds the robot against gravity where it is."""
    plant = scene.plant
    gravity = builder.AddNamedSystem(
        "gravity_compensation",
        InverseDynamics(plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation),
    )
    selector = builder.AddNamedSystem("gravity_feedforward",
                                      MatrixGain(gravity_feedforward_matrix(plant)))
    builder.Connect(plant.get_state_output_port(), gravity.get_input_port_estimated_state())
    builder.Connect(gravity.get_output_port_generalized_force(), selector.get_input_port())
    builder.Connect(selector.get_output_port(), plant.get_actuation_input_port())


def desired_state(plant: MultibodyPlant, model: ModelInstanceIndex,
                  positions: Mapping[str, float]) -> np.ndarray:
    """The desired-state vector ``[q_d, v_d = 0]`` of ``model`` from joint name -> angle (rad).

    Raises ``ValueError`` naming any actuated joint missing from ``positions`` or any name that is
    not an actuated joint of the model.
    """
    names = actuated_joint_names(plant, model)
    missing = [n for n in names if n not in positions]
    unknown = [n for n in positions if n not in names]
    if missing or unknown:
        raise ValueError(f"joint positions: missing {missing}, unknown {unknown}; expected {names}")
    q = np.array([float(positions[n]) for n in names])
    return np.concatenate([q, np.zeros_like(q)])


def held_joints_map(plant: MultibodyPlant, model: ModelInstanceIndex,
                    held: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """``(D, y0)`` of the map ``x_d' = D x_d + y0`` of ``model``'s desired state that passes every
    actuated joint through except those in ``held`` (joint name -> angle, rad), whose desired angle
    stays at that angle and desired speed at 0. Raises ValueError naming a joint that is not an
    actuated joint of the model."""
    names = actuated_joint_names(plant, model)
    unknown = [n for n in held if n not in names]
    if unknown:
        raise ValueError(f"held joints: unknown {unknown}; expected some of {names}")
    n = len(names)
    passed = np.ones(2 * n)
    y0 = np.zeros(2 * n)
    for name, angle in held.items():
        i = names.index(name)
        passed[[i, n + i]] = 0.0
        y0[i] = float(angle)
    return np.diag(passed), y0


def add_stuck_actuators(builder: DiagramBuilder, plant: MultibodyPlant,
                        model: ModelInstanceIndex, held: Mapping[str, float]) -> InputPort:
    """Feed ``model``'s desired-state input through :func:`held_joints_map` (a stateless
    ``AffineSystem`` named ``stuck_actuators``); return the input port that the commanded desired
    state must now be connected to."""
    D, y0 = held_joints_map(plant, model, held)
    size = len(y0)
    system = builder.AddNamedSystem("stuck_actuators", AffineSystem(
        A=np.zeros((0, 0)), B=np.zeros((0, size)), f0=np.zeros(0), C=np.zeros((size, 0)),
        D=D, y0=y0))
    builder.Connect(system.get_output_port(), plant.get_desired_state_input_port(model))
    return system.get_input_port()


def add_position_hold(builder: DiagramBuilder, scene: Scene, arm_q: Mapping[str, float],
                      finger_q: Mapping[str, float]) -> None:
    """Command the arm and the fingers to fixed joint angles (rad) through their position loops."""
    plant = scene.plant
    for name, model, positions in (("arm_command", scene.arm, arm_q),
                                   ("hand_command", scene.hand, finger_q)):
        source = builder.AddNamedSystem(
            name, ConstantVectorSource(desired_state(plant, model, positions)))
        builder.Connect(source.get_output_port(), plant.get_desired_state_input_port(model))


def set_default_joint_positions(plant: MultibodyPlant, positions: Mapping[str, float]) -> None:
    """Set default joint angles (rad) by name; a coupled follower takes its master's angle."""
    for name, value in positions.items():
        plant.GetJointByName(name).set_default_angle(float(value))
    for follower, master in coupled_joints(plant).items():
        if master in positions:
            plant.GetJointByName(follower).set_default_angle(float(positions[master]))
