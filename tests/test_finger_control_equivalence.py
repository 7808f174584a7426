"""The cheaper controller path (issue 17) gives the pre-issue-17 results within rounding: the
finger's step, the kinematics and the controller system's update, against the frozen copy of the
old code in benchmarks/_old_control.py, on seeded random states and commands."""

import sys
from pathlib import Path

import numpy as np
import pytest
from pydrake.common.value import AbstractValue

from adagrasp_drake.control.finger_control import (MODES, ControlGains, FingerCommand,
                                                   FingerState, step)
from adagrasp_drake.control.messages import HandCommand
from adagrasp_drake.robot import hand
from adagrasp_drake.robot.finger_kinematics import FINGER
from adagrasp_drake.systems.finger_controller import HybridFingerController

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import _old_control as old  # noqa: E402

TOLERANCE = 1e-12
"""m, rad (and per second: the velocities are differences of those over 2 ms)."""
H = 0.002
GAINS = ControlGains()


def _random_command(rng) -> FingerCommand:
    q = np.array([rng.uniform(-0.2, 0.2), rng.uniform(0.0, 0.8), rng.uniform(0.3, 1.2)])
    d = rng.normal(size=3)
    d /= np.linalg.norm(d)
    I = FINGER.forward(q) + hand.FINGERTIP_RADIUS * d
    return FingerCommand(str(rng.choice(MODES)), E=I + rng.uniform(0.0, 0.02) * d, d=d, I=I,
                         contact_force=rng.uniform(0.05, 1.0), grasp_force=rng.uniform(0.0, 3.0))


def _trajectories(seed: int, steps: int = 400):
    """(state, command, q, force, strength, impedance_only) inputs along a random run: commands
    and forces switch every few steps, so every mode and state-function value is visited."""
    rng = np.random.default_rng(seed)
    impedance_only = bool(seed % 2)
    strength = hand.THUMB_STRENGTH if seed % 3 == 0 else 1.0
    state, cmd, q = FingerState(), _random_command(rng), np.array([0.0, 0.3, 0.8])
    force = 0.0
    for i in range(steps):
        if rng.random() < 0.03:
            cmd = _random_command(rng)
        if rng.random() < 0.05:
            force = float(rng.choice([0.0, 0.01, 0.3, 2.0]))
        q = np.clip(q + rng.normal(scale=0.01, size=3), FINGER.lower, FINGER.upper)
        yield state, cmd, q, force, strength, impedance_only
        state = step(state, cmd, q, force, GAINS, H, strength=strength,
                     impedance_only=impedance_only)


@pytest.mark.parametrize("seed", range(6))
def test_step_gives_the_old_steps_state_within_rounding(seed):
    states = set()
    for state, cmd, q, force, strength, impedance_only in _trajectories(seed):
        packed = state.pack()
        kw = dict(strength=strength, impedance_only=impedance_only)
        expected = old.step(old.FingerState.unpack(packed), cmd, q, force, GAINS, H, **kw).pack()
        pure = step(state, cmd, q, force, GAINS, H, **kw).pack()
        assert np.array_equal(state.pack(), packed)  # exact: the pure step leaves its input
        owned = step(FingerState.unpack(packed), cmd, q, force, GAINS, H, in_place=True, **kw)
        assert np.max(np.abs(pure - expected)) <= TOLERANCE
        assert np.array_equal(owned.pack(), pure)  # exact: the same arithmetic
        states.add((int(state.mode), int(state.s)))
    assert len(states) >= 5  # the run visited several modes and state-function values


def test_kinematics_give_the_old_results_within_rounding():
    rng = np.random.default_rng(0)
    for q in rng.uniform(FINGER.lower, FINGER.upper, size=(500, 3)):
        p = FINGER.forward(q)
        assert np.max(np.abs(p - old.FINGER.forward(q))) <= TOLERANCE
        assert np.max(np.abs(FINGER.jacobian(q) - old.FINGER.jacobian(q))) <= TOLERANCE
        assert np.max(np.abs(FINGER.inverse(p) - old.FINGER.inverse(p))) <= TOLERANCE
    with pytest.raises(ValueError, match="finite"):
        FINGER.inverse([0.0, np.nan, 0.1])
    with pytest.raises(ValueError, match="finite"):
        FINGER.forward(np.array([0.0, np.inf, 0.1]))


class _OldController(old.ControllerUpdate, HybridFingerController):
    """The system with its pre-issue-17 update."""


def test_the_controller_update_gives_the_old_state_and_outputs_within_rounding(hand_plant):
    plant, _ = hand_plant
    hand_model = plant.GetModelInstanceByName("hand")
    rng = np.random.default_rng(1)
    systems = [cls(plant, hand_model, period=H) for cls in (HybridFingerController,
                                                           _OldController)]
    contexts = [s.CreateDefaultContext() for s in systems]
    nq, nv = plant.num_positions(hand_model), plant.num_velocities(hand_model)
    q_hand = rng.uniform(0.1, 0.6, nq)
    for i in range(300):
        if i % 40 == 0:
            command = HandCommand({f: _random_command(rng) for f in hand.FINGERS})
        forces = np.where(rng.random(5) < 0.5, rng.uniform(0.0, 1.0, 5), 0.0)
        q_hand = q_hand + rng.normal(scale=0.002, size=nq)
        for system, context in zip(systems, contexts):
            system.GetInputPort("hand_state").FixValue(context, np.concatenate([q_hand,
                                                                                np.zeros(nv)]))
            system.GetInputPort("normal_force").FixValue(context, forces)
            system.GetInputPort("command").FixValue(context, AbstractValue.Make(command))
        new, expected = (s.EvalUniquePeriodicDiscreteUpdate(c).get_vector().value()
                         for s, c in zip(systems, contexts))
        assert np.max(np.abs(new - expected)) <= TOLERANCE
        contexts[0].SetDiscreteState(new)
        contexts[1].SetDiscreteState(new)
        for name in ("desired_state", "state_function", "p_BC_commanded"):
            outputs = [s.GetOutputPort(name).Eval(c) for s, c in zip(systems, contexts)]
            assert np.array_equal(*outputs), name  # exact: read from the same state
