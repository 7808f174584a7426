"""The judge reads the plant's truth, never the sensors: one simulated trial judged again with its
tactile signals replaced by heavily noised copies keeps its verdict, and a changed true signal
changes it; a push beyond ``sequence.max_pregrasp_push_mm`` fails it with ``pushed``."""

import numpy as np
import pytest

from adagrasp_drake.paths import diagrams_dir
from adagrasp_drake.sim.diagram import TRUE_CONTACT_SIGNALS
from adagrasp_drake.sim.scenario import load_scenario
from adagrasp_drake.sim.trial import TrialLog, judge, simulate_trial

pytestmark = pytest.mark.slow  # one whole trial, shared by the tests

SENSOR_SIGNALS = ("in_contact", "normal_force", "p_FC", "n_F", "hand_object_force")
"""The tactile sensor's logged outputs, what the strategy sees."""
VOLATILE = ("wall_time_s", "real_time_factor")


@pytest.fixture(scope="module")
def finished():
    """The Φ72 sphere at its nominal pose under force coordination: lifted, held and shaken."""
    scenario = load_scenario(diagrams_dir() / "grasp_sphere_finger.yaml")
    scenario.strategy = "force_coordination"
    scenario.pose_error.dx_mm = scenario.pose_error.dy_mm = 0.0
    return simulate_trial(scenario)


def _verdict(result) -> dict:
    data = result.to_json()
    for name in VOLATILE + ("manifest",):
        data.pop(name, None)
    return data


def _rejudged(finished, signals: dict) -> dict:
    log = TrialLog(finished.log.t, {**finished.log.signals, **signals})
    return _verdict(judge(finished.grasp, finished.context, log, 0.0))


def _noised(log: TrialLog, rng: np.random.Generator) -> dict:
    """Each sensor signal as a sensor gone mad: random touches, forces off by newtons, contact
    points off by centimetres, normals in any direction, a palm pressing 5 N."""
    n = len(log.t)
    normals = rng.normal(size=log["n_F"].shape).reshape(n, -1, 3)
    normals /= np.linalg.norm(normals, axis=2, keepdims=True)
    return {
        "in_contact": rng.integers(0, 2, size=log["in_contact"].shape).astype(float),
        "normal_force": log["normal_force"] + rng.normal(0.0, 2.0, log["normal_force"].shape),
        "p_FC": log["p_FC"] + rng.normal(0.0, 0.01, log["p_FC"].shape),
        "n_F": normals.reshape(n, -1),
        "hand_object_force": log["hand_object_force"] + 5.0,
    }


def test_the_trial_is_a_success_with_true_contacts_of_its_own(finished):
    result = finished.result
    assert result.success, (result.failure_reason, result.notes)
    assert all(f"true_{name}" in finished.log.signals for name in TRUE_CONTACT_SIGNALS)
    assert _rejudged(finished, {}) == _verdict(result)  # judging again changes nothing


def test_noised_sensor_signals_leave_the_verdict_as_it_was(finished):
    noisy = _noised(finished.log, np.random.default_rng(0))
    assert set(noisy) == set(SENSOR_SIGNALS)
    assert _rejudged(finished, noisy) == _verdict(finished.result)


def test_a_changed_true_signal_changes_the_verdict(finished):
    # The truth the judge reads: a palm pressing 5 N, no fingertip touching at the end.
    pressed = _rejudged(finished, {"true_hand_object_force":
                                   finished.log["true_hand_object_force"] + 5.0})
    assert (pressed["success"], pressed["failure_reason"]) == (False, "palm_contact")
    untouched = _rejudged(finished, {"true_in_contact": 0.0 * finished.log["true_in_contact"]})
    assert (untouched["success"], untouched["failure_reason"]) == (False, "no_force_closure")
    assert untouched["final_dq"] is None and untouched["fingers_in_contact"] == []


def test_a_push_beyond_the_limit_fails_the_trial_as_pushed(finished, monkeypatch):
    push = finished.result.pregrasp_object_shift_mm
    sequence = finished.grasp.scenario.sequence
    assert 0.0 < push < sequence.max_pregrasp_push_mm
    monkeypatch.setattr(sequence, "max_pregrasp_push_mm", 0.5 * push)
    pushed = _rejudged(finished, {})
    assert (pushed["success"], pushed["failure_reason"]) == (False, "pushed")
    # the earlier cause wins over a later one: pushed before the palm's contact
    both = _rejudged(finished, {"true_hand_object_force":
                                finished.log["true_hand_object_force"] + 5.0})
    assert both["failure_reason"] == "pushed"
