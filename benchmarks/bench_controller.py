"""Python cost of one update of the finger controller and of the tactile sensor, old and new.

Run by hand: ``python benchmarks/bench_controller.py [--repeat 15]``. Times (median of the repeats,
µs a call) one ``HybridFingerController`` update of the five fingers (all reaching; three pressing
under force control, two reaching; all idle), one finger's ``step`` alone, and the
``TactileSensor``'s measurement of a real contact state (the index fingertip pressing a welded
block, the middle one the table: the scene of tests/test_tactile.py). The OLD figures are those of
the frozen pre-issue-17 code in ``benchmarks/_old_control.py``, timed in the same run on the same
inputs, whose results are checked equal to the new ones. The machine is noisy: read the ratios.
"""

import argparse
import statistics
import sys
import timeit
from pathlib import Path

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder

from adagrasp_drake.control import finger_control
from adagrasp_drake.control.finger_control import ControlGains, FingerCommand
from adagrasp_drake.control.messages import HandCommand
from adagrasp_drake.paths import make_parser
from adagrasp_drake.robot import hand
from adagrasp_drake.robot.finger_kinematics import FINGER
from adagrasp_drake.systems import tactile
from adagrasp_drake.systems.finger_controller import HybridFingerController

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "benchmarks"), str(ROOT / "tests")]
import _old_control as old  # noqa: E402
from test_tactile import _press_scene  # noqa: E402

PERIOD = 0.002
FINGER_Q = {"thumb": (0.0, 0.6, 0.6), "index": (0.0, 0.2, 0.9), "middle": (0.0, 0.2, 0.9),
            "ring": (0.1, 0.2, 0.9), "little": (-0.1, 0.2, 0.9)}
"""Each finger's joint angles (rad): reachable lines ahead of every fingertip."""
D_B = np.array([1.0, 0.0, 0.0])
PRESSING = ("thumb", "index", "middle")
"""The fingers in contact in the mixed case."""


class _OldController(old.ControllerUpdate, HybridFingerController):
    """The system with its pre-issue-17 update."""


def _time(old_call, new_call, repeat: int) -> tuple[float, float]:
    """Median µs of one ``old_call()`` and one ``new_call()``, their repeats interleaved (the
    load of this shared machine changes by the second)."""
    number = max(1, int(0.02 / max(min(timeit.repeat(old_call, number=1, repeat=3)), 1e-7)))
    runs = ([], [])
    for _ in range(repeat):
        for call, times in zip((old_call, new_call), runs):
            times.append(timeit.timeit(call, number=number) / number * 1e6)
    return statistics.median(runs[0]), statistics.median(runs[1])


def _hand():
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(), builder)
    hand_model = make_parser(plant).AddModels(url="package://adagrasp_models/hand/hand.sdf")[0]
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("palm_flange"))
    plant.Finalize()
    context = plant.CreateDefaultContext()
    for f, q in FINGER_Q.items():
        joints = hand.FingerNames(f).joints
        for name, value in zip(joints, (*q, q[2])):
            plant.GetJointByName(name, hand_model).set_angle(context, value)
    state = np.concatenate([plant.GetPositions(context, hand_model),
                            np.zeros(plant.num_velocities(hand_model))])
    return plant, hand_model, state


def _reach_command() -> HandCommand:
    commands = {}
    for f, q in FINGER_Q.items():
        I = FINGER.forward(np.array(q)) + hand.FINGERTIP_RADIUS * D_B
        commands[f] = FingerCommand("reach", E=I + 0.01 * D_B, d=D_B, I=I)
    return HandCommand(commands)


def _controller_cases(plant, hand_model, hand_state):
    """(case, new system, its context, old system, its context) for the three modes."""
    forces = np.array([0.3 if f in PRESSING else 0.0 for f in hand.FINGERS])
    cases = (("all reaching", _reach_command(), np.zeros(5), 10),
             ("3 pressing, 2 reaching", _reach_command(), forces, 20),
             ("all idle", HandCommand(), np.zeros(5), 5))
    for name, command, force, warmup in cases:
        pair = []
        for system_type in (HybridFingerController, _OldController):
            system = system_type(plant, hand_model, period=PERIOD)
            context = system.CreateDefaultContext()
            system.GetInputPort("hand_state").FixValue(context, hand_state)
            system.GetInputPort("command").FixValue(context, AbstractValue.Make(_reach_command()))
            system.GetInputPort("normal_force").FixValue(context, np.zeros(5))
            for i in range(warmup):
                if i == 3:
                    system.GetInputPort("command").FixValue(context, AbstractValue.Make(command))
                    system.GetInputPort("normal_force").FixValue(context, force)
                context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
            pair += [system, context]
        yield (name, *pair)


def _update(system, context):
    """The system's discrete-update callback on ``context``, returning the new state (the
    Eval methods would return the cached result)."""
    values = system.AllocateDiscreteVariables()

    def update():
        system._update(context, values)
        return values.get_vector().value()
    return update


def _check(name: str, new, old_value, tolerance: float = 1e-12) -> None:
    error = float(np.max(np.abs(np.asarray(new) - np.asarray(old_value))))
    if not error <= tolerance:
        raise SystemExit(f"{name}: new and old differ by {error:.3g}")


def _rows(repeat: int):
    plant, hand_model, hand_state = _hand()
    index = hand.FINGERS.index("index")
    for name, new, new_context, old_system, old_context in _controller_cases(
            plant, hand_model, hand_state):
        new_update, old_update = _update(new, new_context), _update(old_system, old_context)
        _check(name, new_update(), old_update())
        yield f"controller update, {name}", *_time(old_update, new_update, repeat)
        if name == "all reaching":
            x = new_context.get_discrete_state(0).get_value()
            n = finger_control.FingerState.SIZE
            packed = x[index * n:(index + 1) * n].copy()
            q = hand_state[new._q_index[index]]
            command = _reach_command()["index"]
            gains = ControlGains()

            def new_step():
                return finger_control.step(finger_control.FingerState.unpack(packed), command, q,
                                           0.0, gains, PERIOD)

            def old_step():
                return old.step(old.FingerState.unpack(packed), command, q, 0.0, gains, PERIOD)

            _check("step", new_step().pack(), old_step().pack())
            yield "step, one reaching finger (with unpack)", *_time(old_step, new_step, repeat)
            yield ("FingerState.unpack + pack",
                   *_time(lambda: old.FingerState.unpack(packed).pack(),
                          lambda: finger_control.FingerState.unpack(packed).pack(), repeat))
    plant, _, _, sensor, _, context = _press_scene(True)
    plant_context = plant.GetMyContextFromRoot(context)
    results = plant.get_contact_results_output_port().Eval(plant_context)
    poses = plant.get_body_poses_output_port().Eval(plant_context)
    X_WF = [poses[int(b)].multiply(X) for b, X in zip(sensor._tip_bodies, sensor._X_BF)]
    args = (results, X_WF, sensor._kinds, tactile.TactileNoise(), None, tactile.ON_THRESHOLD)
    _check("tactile measure", tactile.measure(*args), old.measure(*args))
    yield ("tactile measure (1 touch, 1 table)",
           *_time(lambda: old.measure(*args), lambda: tactile.measure(*args), repeat))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15, help="timing repeats (median)")
    args = parser.parse_args()
    print(f"{'µs a call':<44} {'old':>8} {'new':>8} {'new/old':>8}")
    for name, before, after in _rows(args.repeat):
        print(f"{name:<44} {before:>8.1f} {after:>8.1f} {after / before:>8.2f}")


if __name__ == "__main__":
    main()
