"""Wall time and real-time factor of the paper's four grasp experiments, and the controllers' cost.

Run by hand: ``python benchmarks/bench_trial.py [--strategy adaptive] [--time-step 0.001]
[--held-only]``.
For each ``diagrams/grasp_*.yaml`` it runs the trial (no visualization), then simulates the same
scene for the same simulated time with only the plant, gravity feed-forward and constant
commands (the arm at its start posture, the hand open), and prints both and their ratio: what
the controllers, the sensor, the estimator, the supervisor and the loggers add to the plant.
Then the plant alone from each trial's holding state, to show what the fingertip contacts cost.
Goals (issue 6): real-time factor >= 1.0 for an adaptive trial, ratio <= 1.25.
"""

import argparse
import time

from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from adagrasp_drake.control.messages import Phase
from adagrasp_drake.sim.diagram import build_grasp_diagram
from adagrasp_drake.paths import diagrams_dir
from adagrasp_drake.sim.actuation import (
    add_gravity_feedforward,
    add_position_hold,
    set_default_joint_positions,
)
from adagrasp_drake.sim.scenario import load_scenario
from adagrasp_drake.sim.scene import add_scene
from adagrasp_drake.robot.joints import ARM_JOINTS, finger_joint_names
from adagrasp_drake.sim.trial import run_trial

EXPERIMENTS = ("sphere_finger", "sphere_arm", "cylinder", "block")


def bare_plant_wall(scenario, simulated_s: float) -> float:
    """Wall time (s) of ``simulated_s`` of the scenario's scene with constant commands."""
    grasp = build_grasp_diagram(scenario)  # for the start posture the trial uses
    plant = grasp.scene.plant
    context = plant.CreateDefaultContext()
    arm_q = {n: plant.GetJointByName(n).get_angle(context) for n in ARM_JOINTS}
    finger_q = {n: plant.GetJointByName(n).get_angle(context) for n in finger_joint_names()}
    builder = DiagramBuilder()
    scene = add_scene(builder, scenario.scene_config())
    set_default_joint_positions(scene.plant, {**arm_q, **finger_q})
    add_gravity_feedforward(builder, scene)
    add_position_hold(builder, scene, arm_q, finger_q)
    simulator = Simulator(builder.Build())
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(simulated_s)
    return time.perf_counter() - start


def held_state(scenario):
    """The plant state and the arm and hand controllers' commands at the start of the trial's
    hold phase (the object held in the fingertips)."""
    grasp = build_grasp_diagram(scenario)
    simulator = Simulator(grasp.diagram)
    context = simulator.get_mutable_context()
    supervisor = grasp.supervisor.GetMyContextFromRoot(context)
    while grasp.supervisor.memory(supervisor).phase is not Phase.HOLD:
        if grasp.supervisor.memory(supervisor).done or context.get_time() > 60.0:
            raise RuntimeError(f"{scenario.object}: the trial never reached the hold phase")
        simulator.AdvanceTo(context.get_time() + 0.1)
    plant = grasp.scene.plant
    state = plant.GetPositionsAndVelocities(plant.GetMyContextFromRoot(context))
    commands = [system.GetOutputPort("desired_state").Eval(system.GetMyContextFromRoot(context))
                for system in (grasp.arm_controller, grasp.controller)]
    return state, commands


def held_plant(scenario, commands):
    """(diagram, scene): the scenario's plant with gravity feed-forward and the arm and hand
    ``commands`` held constant, no controllers."""
    builder = DiagramBuilder()
    scene = add_scene(builder, scenario.scene_config())
    add_gravity_feedforward(builder, scene)
    for model, command in zip((scene.arm, scene.hand), commands):
        source = builder.AddSystem(ConstantVectorSource(command))
        builder.Connect(source.get_output_port(), scene.plant.get_desired_state_input_port(model))
    return builder.Build(), scene


def held_plant_rtf(scenario, simulated_s: float = 2.0) -> float:
    """Real-time factor of the plant alone, with constant commands, from the state the trial of
    ``scenario`` reaches once the object is held (the start of its hold phase): the plant's own
    cost with the fingertip contacts, without the controllers."""
    state, commands = held_state(scenario)
    diagram, scene = held_plant(scenario, commands)
    bare = Simulator(diagram)
    scene.plant.SetPositionsAndVelocities(
        scene.plant.GetMyMutableContextFromRoot(bare.get_mutable_context()), state)
    bare.Initialize()
    start = time.perf_counter()
    bare.AdvanceTo(simulated_s)
    return simulated_s / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--strategy", default="adaptive")
    parser.add_argument("--time-step", type=float, default=None, help="plant time step, s")
    parser.add_argument("--experiments", nargs="+", default=list(EXPERIMENTS))
    parser.add_argument("--held-only", action="store_true",
                        help="only the plant alone from each trial's holding state")
    args = parser.parse_args()
    if not args.held_only:
        print(f"{'experiment':<14} {'result':<18} {'sim s':>6} {'wall s':>7} {'RTF':>5} "
              f"{'bare wall s':>11} {'bare RTF':>8} {'ratio':>6}")
    for name in [] if args.held_only else args.experiments:
        scenario = load_scenario(diagrams_dir() / f"grasp_{name}.yaml")
        scenario.strategy = args.strategy
        if args.time_step is not None:
            scenario.plant.time_step = args.time_step
        result, _ = run_trial(scenario)
        bare = bare_plant_wall(scenario, result.sim_time_s)
        outcome = "success" if result.success else result.failure_reason
        print(f"{name:<14} {outcome:<18} {result.sim_time_s:>6.2f} {result.wall_time_s:>7.2f} "
              f"{result.real_time_factor:>5.2f} {bare:>11.2f} {result.sim_time_s / bare:>8.2f} "
              f"{result.wall_time_s / bare:>6.2f}")
    print("\nThe plant alone with constant commands from the start of each hold phase (the object"
          " in the fingertips), 2 s:")
    for name in args.experiments:
        scenario = load_scenario(diagrams_dir() / f"grasp_{name}.yaml")
        if args.time_step is not None:
            scenario.plant.time_step = args.time_step
        print(f"{name:<14} real-time factor {held_plant_rtf(scenario):.2f}")


if __name__ == "__main__":
    main()
