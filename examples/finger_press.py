"""One finger reaching, touching and pressing a welded block: fingertip position, force and s_i.

    python examples/finger_press.py [--png finger_press.png] [--contact-force 0.5] [--grasp-force 2]

The hand is welded fingers-down; the little finger reaches along +x_W at 4 mm/s towards a welded
box 3 mm ahead, touches it (s 0 -> 1), holds the contact force under force control, and at
``--grasp-at`` seconds gets the grasp command (s -> 2: impedance with the target inside the box,
the grasp force from the stiffness). Writes a PNG of the three against time, like the paper's
Figures 16 and 22, and prints the forces it measured.
"""

import argparse
from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from pydrake.common.value import AbstractValue  # noqa: E402
from pydrake.math import RigidTransform, RotationMatrix  # noqa: E402
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig  # noqa: E402
from pydrake.systems.analysis import Simulator  # noqa: E402
from pydrake.systems.framework import DiagramBuilder  # noqa: E402
from pydrake.systems.primitives import VectorLogSink  # noqa: E402

from adagrasp_drake.robot import hand  # noqa: E402
from adagrasp_drake.control.finger_control import FingerCommand  # noqa: E402
from adagrasp_drake.robot.finger_kinematics import FINGER  # noqa: E402
from adagrasp_drake.paths import make_parser  # noqa: E402
from adagrasp_drake.sim.actuation import add_gravity_feedforward, set_default_joint_positions  # noqa: E402
from adagrasp_drake.control.messages import HandCommand  # noqa: E402
from adagrasp_drake.systems.finger_controller import (HybridFingerController,  # noqa: E402
                                                      connect_finger_controller)
from adagrasp_drake.systems.tactile import TactileSensor, connect_tactile_sensor  # noqa: E402

FINGER_NAME = "little"
Q_START = (0.0, 0.0, 1.0)
"""The little finger's start (rad): its tip hooks forward and can move 40 mm along +x_B."""
OTHERS_Q = {"thumb": (0.0, 0.6, 0.6), "index": (0.0, 0.0, 1.1), "middle": (0.0, 0.0, 1.1),
            "ring": (0.0, 0.0, 1.1)}
GAP = 0.003
SPEED = 0.004
PERIOD = 0.002
BOX_SDF = """<?xml version="1.0"?>
<sdf version="1.9" xmlns:drake="http://drake.mit.edu"><model name="box"><link name="box">
<inertial><mass>0.2</mass><inertia><ixx>1e-4</ixx><iyy>1e-4</iyy><izz>1e-4</izz></inertia></inertial>
<visual name="v"><geometry><box><size>0.04 0.04 0.04</size></box></geometry></visual>
<collision name="c"><geometry><box><size>0.04 0.04 0.04</size></box></geometry>
<drake:proximity_properties><drake:rigid_hydroelastic/><drake:mu_dynamic>1</drake:mu_dynamic>
<drake:mu_static>1</drake:mu_static></drake:proximity_properties></collision></link></model></sdf>"""


def press(contact_force: float, grasp_force: float, grasp_at: float, duration: float) -> dict:
    """Simulate the press; return the logs (time, position along d in mm, force, s)."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=0.001, discrete_contact_approximation="sap"), builder)
    parser = make_parser(plant)
    hand_model = parser.AddModels(url="package://adagrasp_models/hand/hand.sdf")[0]
    X_WP = RigidTransform(RotationMatrix.MakeXRotation(np.pi), [0.0, 0.0, 0.25])
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("palm_flange"), X_WP)
    X_WB = X_WP.multiply(hand.FINGER_BASES[FINGER_NAME])
    d_B = np.array([1.0, 0.0, 0.0])
    I = FINGER.forward(Q_START) + hand.FINGERTIP_RADIUS * d_B
    E = I + GAP * d_B
    box = parser.AddModelsFromString(BOX_SDF, "sdf")[0]
    d_W = X_WB.rotation().multiply(d_B)  # +x_W: the box needs no rotation
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("box", box),
                     RigidTransform(X_WB.multiply(E) + 0.02 * d_W))
    plant.Finalize()
    positions = {}
    for f, q in {**OTHERS_Q, FINGER_NAME: Q_START}.items():
        positions.update(zip(hand.FingerNames(f).actuated_joints, q))
    set_default_joint_positions(plant, positions)
    add_gravity_feedforward(builder, SimpleNamespace(plant=plant))
    sensor = builder.AddSystem(TactileSensor(plant, scene_graph, [plant.GetBodyByName("box")],
                                             period=PERIOD))
    connect_tactile_sensor(builder, plant, sensor)
    controller = builder.AddSystem(HybridFingerController(plant, hand_model, period=PERIOD))
    connect_finger_controller(builder, plant, hand_model, controller, sensor)
    logs = {}
    for name, port in (("s", controller.GetOutputPort("state_function")),
                       ("force", sensor.GetOutputPort("normal_force")),
                       ("x_c", controller.GetOutputPort("p_BC_commanded")),
                       ("hand", plant.get_state_output_port(hand_model))):
        logs[name] = builder.AddSystem(VectorLogSink(port.size(), publish_period=0.001))
        builder.Connect(port, logs[name].get_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_context()
    command_port = controller.GetInputPort("command")
    controller_context = controller.GetMyMutableContextFromRoot(context)
    reach = FingerCommand("reach", E=E, d=d_B, I=I, contact_force=contact_force, speed=SPEED)
    command_port.FixValue(controller_context, AbstractValue.Make(HandCommand({FINGER_NAME: reach})))
    simulator.AdvanceTo(grasp_at)
    grasp = FingerCommand("grasp", E=E, d=d_B, I=I, contact_force=contact_force,
                          grasp_force=grasp_force, speed=SPEED)
    command_port.FixValue(controller_context, AbstractValue.Make(HandCommand({FINGER_NAME: grasp})))
    simulator.AdvanceTo(duration)

    i = hand.FINGERS.index(FINGER_NAME)
    got = {name: log.FindLog(context) for name, log in logs.items()}
    model_positions = list(plant.GetPositionsFromArray(
        hand_model, np.arange(plant.num_positions(), dtype=float)).astype(int))
    q_index = [model_positions.index(plant.GetJointByName(j).position_start())
               for j in hand.FingerNames(FINGER_NAME).actuated_joints]
    tips = np.array([FINGER.forward(q) for q in got["hand"].data()[q_index].T])
    I_c = reach.tip_line[0]
    return {
        "t": got["s"].sample_times(),
        "tip_mm": (tips - I_c) @ d_B * 1e3,
        "commanded_mm": (got["x_c"].data()[3 * i:3 * i + 3].T - I_c) @ d_B * 1e3,
        "force": got["force"].data()[i],
        "s": got["s"].data()[i],
        "contact_mm": GAP * 1e3,
    }


def plot(run: dict, png: str, contact_force: float, grasp_force: float) -> None:
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 7))
    axes[0].plot(run["t"], run["tip_mm"], label="fingertip (measured)")
    axes[0].plot(run["t"], run["commanded_mm"], "--", label="commanded")
    axes[0].axhline(run["contact_mm"], color="gray", lw=0.8, label="block face")
    axes[0].set_ylabel("along d (mm)")
    axes[0].legend(loc="lower right")
    axes[1].plot(run["t"], run["force"])
    for value, label in ((contact_force, "F_c"), (grasp_force, "F_g")):
        axes[1].axhline(value, color="gray", lw=0.8, ls=":")
        axes[1].annotate(label, (run["t"][0], value), va="bottom")
    axes[1].set_ylabel("normal force (N)")
    axes[2].step(run["t"], run["s"], where="post")
    axes[2].set_yticks([-1, 0, 1, 2])
    axes[2].set_ylabel("state function s")
    axes[2].set_xlabel("time (s)")
    fig.suptitle(f"{FINGER_NAME} finger pressing a welded block")
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--png", default="finger_press.png")
    parser.add_argument("--contact-force", type=float, default=0.5, help="F_c, N")
    parser.add_argument("--grasp-force", type=float, default=2.0, help="F_g, N")
    parser.add_argument("--grasp-at", type=float, default=1.5, help="grasp command time, s")
    parser.add_argument("--duration", type=float, default=2.5, help="simulated time, s")
    args = parser.parse_args()
    run = press(args.contact_force, args.grasp_force, args.grasp_at, args.duration)
    plot(run, args.png, args.contact_force, args.grasp_force)
    t, F = run["t"], run["force"]
    touch = t[np.argmax(run["s"] >= 1)]
    contact = (t > args.grasp_at - 0.3) & (t < args.grasp_at)
    grasp = t > args.duration - 0.3
    print(f"touch (s 0 -> 1) at {touch:.3f} s; contact force {F[contact].mean():.3f} N "
          f"(F_c {args.contact_force} N); grasp force {F[grasp].mean():.3f} N "
          f"(F_g {args.grasp_force} N); plot written to {args.png}")


if __name__ == "__main__":
    main()
