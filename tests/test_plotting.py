"""The trial figure: a valid PNG from a synthetic log, ValueError and no file for a bad log or
folder."""

import numpy as np
import pytest

from adagrasp_drake.sim import plotting
from adagrasp_drake.control.finger_control import CONTACT, FREE, GRASP, MISSED
from adagrasp_drake.robot.hand import FINGERS
from adagrasp_drake.control.messages import Phase
from adagrasp_drake.sim.trial import TrialLog

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
PERIOD = 0.01
SCHEDULE = (("approach", 0.0), ("pregrasp", 0.6), ("estimate", 1.5),
            ("grasp", 1.6), ("lift", 2.2), ("hold", 2.8), ("shake", 3.2), ("success", 3.9))
"""Phase names and their start times, s."""


def synthetic_log(n: int = 400) -> TrialLog:
    """A made-up trial of ``n`` samples: fingers close from 0.6 s, four touch in the pre-grasp
    (the little finger misses), all grasp from 1.6 s with a few newtons."""
    t = np.arange(n) * PERIOD
    phase = np.zeros(n)
    for name, start in SCHEDULE:
        phase[t >= start] = Phase(name).index
    rng = np.random.default_rng(0)
    p0 = rng.uniform(-0.05, 0.05, size=(len(FINGERS), 3))
    direction = rng.normal(size=(len(FINGERS), 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    reach = np.linspace(0.02, 0.04, len(FINGERS))
    travel = np.clip((t - 0.6) / 1.0, 0.0, 1.0)[:, None] * reach[None]
    p = p0[None] + travel[:, :, None] * direction[None]
    state = np.full((n, len(FINGERS)), float(FREE))
    force = np.zeros((n, len(FINGERS)))
    for i in range(len(FINGERS)):
        touch = 1.1 + 0.08 * i
        if FINGERS[i] == "little":
            state[t >= touch, i] = MISSED
            continue
        state[t >= touch, i] = CONTACT
        force[t >= touch, i] = 0.3
        state[t >= 1.6, i] = GRASP
        force[t >= 1.6, i] = 2.0 + 0.5 * i + 0.1 * np.sin(8 * t[t >= 1.6])
    signals = {"phase": phase[:, None], "p_BC_commanded": p.reshape(n, -1),
               "normal_force": force, "state_function": state,
               "in_contact": (force > 0.05).astype(float)}
    return TrialLog(t, signals)


def test_the_trial_plot_is_a_valid_png_at_the_given_path(tmp_path):
    path = tmp_path / "trial.png"
    written = plotting.write_trial_plot(synthetic_log(), path, title="sphere_d72, adaptive")
    assert written == path
    data = path.read_bytes()
    assert data.startswith(PNG_SIGNATURE)
    assert len(data) > 20_000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trial.png"]


def test_the_trial_plot_replaces_an_existing_file(tmp_path):
    path = tmp_path / "trial.png"
    path.write_bytes(b"old")
    plotting.write_trial_plot(synthetic_log(), str(path))
    assert path.read_bytes().startswith(PNG_SIGNATURE)


def test_a_missing_signal_raises_naming_it_and_writes_nothing(tmp_path):
    log = synthetic_log()
    del log.signals["normal_force"]
    with pytest.raises(ValueError, match="normal_force"):
        plotting.write_trial_plot(log, tmp_path / "trial.png")
    assert list(tmp_path.iterdir()) == []


def test_a_signal_of_the_wrong_width_raises_and_writes_nothing(tmp_path):
    log = synthetic_log()
    log.signals["p_BC_commanded"] = log["p_BC_commanded"][:, :12]
    with pytest.raises(ValueError, match="p_BC_commanded.*15"):
        plotting.write_trial_plot(log, tmp_path / "trial.png")
    assert list(tmp_path.iterdir()) == []


def test_a_phase_outside_the_phases_raises_and_writes_nothing(tmp_path):
    log = synthetic_log()
    log.signals["phase"][-1, 0] = len(Phase)
    with pytest.raises(ValueError, match="phase"):
        plotting.write_trial_plot(log, tmp_path / "trial.png")
    assert list(tmp_path.iterdir()) == []


def test_an_empty_log_raises_and_writes_nothing(tmp_path):
    log = TrialLog(np.zeros(0), {name: np.zeros((0, width))
                                 for name, width in plotting.SIGNAL_WIDTHS.items()})
    with pytest.raises(ValueError, match="empty"):
        plotting.write_trial_plot(log, tmp_path / "trial.png")
    assert list(tmp_path.iterdir()) == []


def test_a_missing_folder_raises_and_creates_nothing(tmp_path):
    folder = tmp_path / "missing"
    with pytest.raises(ValueError, match="does not exist"):
        plotting.write_trial_plot(synthetic_log(), folder / "trial.png")
    assert not folder.exists()
    assert list(tmp_path.iterdir()) == []
