"""Injected faults in real trials: what the physics does and what the supervisor makes of it.

One shortened trial per fault (module fixtures): the Φ72 sphere or the block at zero pose error,
adaptive strategy, the palm 20 mm above its pre-grasp pose, a 60 mm lift, 0.5 s hold and a
10 mm shake, the ideal sensor (so that what happens is the fault's, not the noise's). The
supervisor is never told of a fault: it sees a dead sensor or a stuck finger only through the
tactile and joint signals (no touch; a stuck finger's joints lag its command).
"""

import pytest

from adagrasp_drake.sim.scenario import Scenario
from adagrasp_drake.sim.trial import run_trial

pytestmark = pytest.mark.slow  # every test here simulates for seconds, or shares a simulation


def _trial(obj: str, **faults) -> dict:
    scenario = Scenario(object=obj, strategy="adaptive")
    scenario.sequence.approach_height_mm = 20.0
    scenario.sequence.lift_mm = 60.0
    scenario.sequence.hold_s = 0.5
    scenario.sequence.shake_mm = 10.0
    scenario.tactile.ideal = True
    for name, value in faults.items():
        setattr(scenario.faults, name, value)
    result, _ = run_trial(scenario)
    return result.to_json()


@pytest.fixture(scope="module")
def dead_sensor():
    return _trial("sphere_d72", dead_sensor_fingers=["little"])


@pytest.fixture(scope="module")
def stuck_finger():
    return _trial("block_31x62x100", stuck_fingers=["ring"])


@pytest.fixture(scope="module")
def low_friction():
    return _trial("sphere_d72", friction_scale=0.2)


@pytest.fixture(scope="module")
def heavy_object():
    return _trial("sphere_d72", mass_scale=5.0)


def test_a_dead_sensor_finger_pushes_the_sphere_unfelt_and_the_other_four_lift_it(dead_sensor):
    result = dead_sensor
    # the finger pressed on unfelt to the end of its line: a real push, beyond what the judge
    # allows (sequence.max_pregrasp_push_mm), though the four lift the sphere
    assert result["failure_reason"] == "pushed", (result["failure_reason"], result["notes"])
    assert result["pregrasp_object_shift_mm"] > 3.0
    assert any(note.startswith("grasping without little, which never reported contact")
               for note in result["notes"])
    assert "little" not in result["fingers_in_contact"]
    assert len(result["fingers_in_contact"]) == 4
    assert result["object_lift_mm"] > 50.0 and result["final_dq"] < 0.0
    assert "faults injected: dead tactile sensor: little" in result["notes"]


def test_a_stuck_finger_of_a_three_finger_grasp_fails_with_finger_fault(stuck_finger):
    result = stuck_finger
    assert not result["success"] and result["failure_reason"] == "finger_fault"
    # its joints lag the command: a fault, not a miss
    assert any(note.startswith("held back without a touch") and "ring" in note
               for note in result["notes"])
    assert any(note.startswith("ring never reported contact (ring held back: stuck")
               for note in result["notes"])
    assert [p["name"] for p in result["phases"]][-2:] == ["estimate", "failed"]
    assert result["object_lift_mm"] < 1.0
    assert "faults injected: stuck: ring" in result["notes"]


@pytest.mark.parametrize("trial, fault", [("low_friction", "friction x0.2"),
                                          ("heavy_object", "mass x5")])
def test_a_fifth_of_the_friction_or_five_times_the_mass_drops_the_sphere_as_the_lift_starts(
        request, trial, fault):
    """The planned forces hold three times the model's weight at the model's friction: not
    five times the weight, nor the weight at a fifth of the friction."""
    result = request.getfixturevalue(trial)
    assert not result["success"] and result["failure_reason"] == "dropped"
    assert [p["name"] for p in result["phases"]][-2:] == ["lift", "failed"]
    assert result["object_lift_mm"] < 5.0
    assert f"faults injected: {fault}" in result["notes"]
