"""The golden-trace comparison on synthetic traces, and the golden files' reading and writing.

The real trials are compared with their golden traces where they are simulated
(tests/test_grasp_trial.py); the mutations in tests/test_golden_mutations.py.
"""

import copy
import math
from pathlib import Path

import numpy as np
import pytest

from adagrasp_drake.sim import golden

from adagrasp_drake.robot import hand
from adagrasp_drake.sim.golden import TOLERANCES, Trace, compare

GOLDEN_DIR = Path(__file__).parent / "golden"

PHASES = [("approach", 0.0, 1.0), ("pregrasp", 1.0, 2.5), ("grasp", 2.5, 3.0),
          ("lift", 3.0, 4.0), ("success", 4.0, 4.0)]
SWITCHES = [[(0.0, 0), (1.6, 1), (2.51, 2)], [(0.0, 0), (1.8, 1), (2.51, 2)],
            [(0.0, 0), (2.0, 1), (2.51, 2)], [(0.0, 0)], [(0.0, 0), (2.3, -1)]]


def _trace(phases=PHASES, switches=SWITCHES) -> Trace:
    """A smooth synthetic trace: slow motions (0.1 mm/s, 1 mrad/s) and forces (0.01 N/s), so
    that moving a phase by a few tens of ms moves no sample beyond its tolerance."""
    t, owner = golden.sample_times(phases)
    fingers = np.arange(len(hand.FINGERS))
    signals = {
        "object_position": np.column_stack([0.6 + 1e-4 * t, 0.01 + 0 * t, 0.036 + 0 * t]),
        "object_rotation": np.column_stack([0 * t, 0 * t, 1e-3 * t]),
        "tip_position": 0.05 * fingers[None, :, None] + 1e-4 * t[:, None, None]
        * np.ones((1, 5, 3)),
        "normal_force": 0.01 * t[:, None] + 0.01 * fingers[None, :],
        "state_function": np.zeros((len(t), 5)),
    }
    return Trace(list(phases), t, owner, signals, copy.deepcopy(switches), {"note": "synthetic"})


def _row(trace: Trace, time: float) -> int:
    return int(np.argmin(np.abs(trace.t - time)))


def test_a_trace_samples_each_phase_at_20_hz_from_its_start():
    trace = _trace()
    pregrasp = trace.t[trace.phase_samples(1)]
    assert pregrasp[0] == pytest.approx(1.0, abs=1e-12)
    assert np.diff(pregrasp) == pytest.approx(np.full(len(pregrasp) - 1, 0.05), abs=1e-12)
    assert len(pregrasp) == 30  # 1.0 .. 2.45: the end belongs to the next phase
    assert len(trace.phase_samples(4)) == 1  # the terminal phase: its start only


def test_identical_traces_do_not_diverge():
    assert compare(_trace(), _trace()) is None
    assert compare(_trace(), _trace(), prefix=True) is None


@pytest.mark.parametrize("signal, finger, time, phase", [
    ("normal_force", "middle", 1.5, "pregrasp"),
    ("tip_position", "ring", 2.6, "grasp"),
    ("object_position", None, 0.35, "approach"),
    ("object_rotation", None, 3.5, "lift"),
])
def test_a_perturbation_beyond_tolerance_is_reported_with_signal_finger_and_time(
        signal, finger, time, phase):
    new = _trace()
    k = _row(new, time)
    step = 3.0 * TOLERANCES[signal]
    if finger is None:
        new.signals[signal][k, 2] += step
    else:
        i = hand.FINGERS.index(finger)
        new.signals[signal][k, i] += step if signal == "normal_force" else np.array([0, 0, step])
    found = compare(_trace(), new)
    assert found is not None
    assert (found.signal, found.finger, found.phase) == (signal, finger, phase)
    assert found.time == pytest.approx(time, abs=1e-9)
    assert found.tolerance == TOLERANCES[signal]
    text = str(found)
    assert signal in text and f"t = {time:.3f} s" in text
    if finger is not None:
        assert finger in text


def test_a_perturbation_within_tolerance_is_accepted():
    new = _trace()
    k = _row(new, 1.5)
    new.signals["normal_force"][k, 2] += 0.5 * TOLERANCES["normal_force"]
    new.signals["tip_position"][k, 3, 0] += 0.5 * TOLERANCES["tip_position"]
    assert compare(_trace(), new) is None


def test_a_phase_tolerance_widens_that_phase_only():
    wider = {"phases": {"pregrasp": {"normal_force": 10 * TOLERANCES["normal_force"]}}}
    new = _trace()
    new.signals["normal_force"][_row(new, 1.5), 2] += 3 * TOLERANCES["normal_force"]
    assert compare(_trace(), new, tolerances=wider) is None
    assert compare(_trace(), new).phase == "pregrasp"
    new.signals["normal_force"][_row(new, 2.75), 2] += 3 * TOLERANCES["normal_force"]
    found = compare(_trace(), new, tolerances=wider)
    assert (found.phase, found.tolerance) == ("grasp", TOLERANCES["normal_force"])


@pytest.mark.parametrize("trial", list(golden.PHASE_TOLERANCES))
def test_each_phase_tolerance_names_a_phase_of_its_golden_file_and_only_widens(trial):
    assert trial in golden.TRIALS
    phases = {name for name, _, _ in golden.load(GOLDEN_DIR / golden.file_name(*trial)).phases}
    for phase, wider in golden.PHASE_TOLERANCES[trial].items():
        assert phase in phases
        assert set(wider) <= set(golden.SAMPLED) - {"state_function"}
        assert all(value > TOLERANCES[name] for name, value in wider.items())
    assert golden.tolerances_for(*trial)["phases"] == golden.PHASE_TOLERANCES[trial]
    assert golden.tolerances_for("sphere_finger", "adaptive") == {"phases": {}}


def test_the_first_of_two_divergences_is_reported():
    new = _trace()
    new.signals["normal_force"][_row(new, 3.2), 0] += 1.0
    new.signals["tip_position"][_row(new, 1.25), 4, 1] += 0.01
    found = compare(_trace(), new)
    assert (found.signal, found.finger) == ("tip_position", "little")
    assert found.time == pytest.approx(1.25, abs=1e-9)


def test_the_golden_and_new_values_are_reported():
    new = _trace()
    k = _row(new, 2.0)
    new.signals["normal_force"][k, 1] = 5.0
    found = compare(_trace(), new)
    assert found.golden == pytest.approx(_trace().signals["normal_force"][k, 1], abs=1e-12)
    assert found.new == 5.0  # exact: the value assigned above, read back


def test_a_different_phase_sequence_is_reported():
    other = [("approach", 0.0, 1.0), ("pregrasp", 1.0, 2.5), ("estimate", 2.5, 3.0),
             ("lift", 3.0, 4.0), ("success", 4.0, 4.0)]
    found = compare(_trace(), _trace(other))
    assert found.signal == "phase"
    assert (found.golden, found.new, found.phase_index) == ("grasp", "estimate", 2)
    assert found.time == pytest.approx(2.5, abs=1e-12)


def test_a_missing_or_extra_phase_is_reported():
    shorter = PHASES[:3] + [("failed", 3.0, 3.0)]
    found = compare(_trace(), _trace(shorter))
    assert found.signal == "phase" and (found.golden, found.new) == ("lift", "failed")
    longer = PHASES[:4] + [("hold", 4.0, 5.0), ("success", 5.0, 5.0)]
    found = compare(_trace(), _trace(longer))
    assert found.signal == "phase" and found.phase_index == 4


def _shifted(phases, j: int, shift: float):
    """``phases`` with phase ``j`` and every later one starting ``shift`` s later."""
    out = []
    for k, (name, start, end) in enumerate(phases):
        out.append((name, start + (shift if k >= j else 0.0),
                    end + (shift if k >= j - 1 else 0.0)))
    return out


def test_a_phase_of_a_slightly_different_length_compares_up_to_the_shorter():
    longer = _shifted(PHASES, 2, 0.01)  # the pregrasp ends 10 ms later: one sample more
    assert len(_trace(longer).phase_samples(1)) == len(_trace().phase_samples(1)) + 1
    assert compare(_trace(), _trace(longer)) is None
    assert compare(_trace(longer), _trace()) is None


def test_a_phase_starting_beyond_the_time_tolerance_is_reported():
    late = _shifted(PHASES, 2, 1.5 * TOLERANCES["phase_time"])
    found = compare(_trace(), _trace(late))
    assert (found.signal, found.phase) == ("phase_time", "grasp")
    assert found.time == pytest.approx(2.5, abs=1e-12)


def _switch_moved(finger: int, k: int, shift: float):
    switches = copy.deepcopy(SWITCHES)
    t, v = switches[finger][k]
    switches[finger][k] = (t + shift, v)
    return switches


def test_a_state_function_switch_shifted_within_the_time_tolerance_is_accepted():
    within = 0.5 * TOLERANCES["switch_time"]
    assert compare(_trace(), _trace(switches=_switch_moved(1, 1, within))) is None
    assert compare(_trace(), _trace(switches=_switch_moved(1, 1, -within))) is None


def test_a_state_function_switch_shifted_beyond_the_time_tolerance_is_reported():
    found = compare(_trace(), _trace(switches=_switch_moved(1, 1, 1.5 * TOLERANCES["switch_time"])))
    assert (found.signal, found.finger, found.phase) == ("switch_time", "index", "pregrasp")
    assert found.time == pytest.approx(1.8, abs=1e-9)


def test_a_switch_is_timed_within_its_phase():
    """The whole trace 0.2 s later from the pregrasp on: the switches move with their phases."""
    late = _shifted(PHASES, 1, 0.2)
    switches = [[(t + (0.2 if t > 1.0 else 0.0), v) for t, v in finger] for finger in SWITCHES]
    tolerances = {"phase_time": 1.0}
    assert compare(_trace(), _trace(late, switches), tolerances=tolerances) is None


def test_another_state_function_value_or_an_extra_switch_is_reported():
    switches = copy.deepcopy(SWITCHES)
    switches[4][1] = (2.3, 1)
    found = compare(_trace(), _trace(switches=switches))
    assert (found.signal, found.finger, found.golden, found.new) == (
        "state_function", "little", -1, 1)
    switches = copy.deepcopy(SWITCHES)
    switches[3].append((1.9, 1))
    found = compare(_trace(), _trace(switches=switches))
    assert (found.signal, found.finger, found.new) == ("state_function", "ring", 1)
    assert found.time == pytest.approx(1.9, abs=1e-12)


def test_a_blip_of_the_state_function_shorter_than_the_time_tolerance_is_not_compared():
    blip = 0.4 * TOLERANCES["switch_time"]
    switches = copy.deepcopy(SWITCHES)
    switches[1][1:2] = [(1.8, 1), (1.9, 0), (1.9 + blip, 1)]  # lost for a moment, found again
    assert compare(_trace(), _trace(switches=switches)) is None
    switches[1][1:4] = [(1.8, 1), (1.9, 0), (1.9 + 2.5 * TOLERANCES["switch_time"], 1)]
    found = compare(_trace(), _trace(switches=switches))
    assert (found.signal, found.finger, found.new) == ("state_function", "index", 0)
    assert found.time == pytest.approx(1.9, abs=1e-12)


def test_steady_switches_drop_blips_and_merge_what_they_split():
    blips = [(0.0, 0), (1.3, 1), (1.46, 0), (1.47, 1), (3.57, -1), (3.59, 1), (3.73, -1),
             (9.68, 0), (9.73, 2)]
    assert golden.steady_switches(blips, 0.025) == [(0.0, 0), (1.3, 1), (3.73, -1), (9.68, 0),
                                                     (9.73, 2)]


def _prefix(end: float, phases=PHASES, switches=SWITCHES) -> Trace:
    """The first ``end`` s of a trace (a trial stopped early)."""
    cut = [(n, a, min(b, end)) for n, a, b in phases if a < end]
    return _trace(cut, [[(t, v) for t, v in finger if t <= end] for finger in switches])


def test_a_prefix_is_compared_where_it_stops():
    short = _prefix(1.7)
    assert compare(_trace(), short, prefix=True) is None
    found = compare(_trace(), short)
    assert found.signal == "phase" and found.golden == "grasp" and found.new is None
    short.signals["normal_force"][_row(short, 1.6), 0] += 1.0
    found = compare(_trace(), short, prefix=True)
    assert (found.signal, found.finger) == ("normal_force", "thumb")


def test_a_prefix_still_in_a_phase_the_golden_trace_had_left_is_reported():
    slow = [("approach", 0.0, 1.0), ("pregrasp", 1.0, 3.2)]  # the golden pregrasp ended at 2.5
    found = compare(_trace(), _trace(slow), prefix=True)
    assert found.signal == "phase" and found.golden == "grasp" and found.new == "pregrasp"


def test_a_prefix_missing_a_switch_before_its_end_is_reported():
    switches = copy.deepcopy(SWITCHES)
    switches[0] = [(0.0, 0)]  # the thumb never touches
    found = compare(_trace(), _prefix(2.0, switches=switches), prefix=True)
    assert (found.signal, found.finger, found.golden) == ("state_function", "thumb", 1)
    assert found.time == pytest.approx(1.6, abs=1e-12)


def test_largest_differences_names_the_signal_finger_and_time():
    new = _trace()
    new.signals["normal_force"][_row(new, 2.2), 3] += 0.05
    largest = golden.largest_differences(_trace(), new)
    value, finger, time = largest["normal_force"]
    assert value == pytest.approx(0.05, abs=1e-9)
    assert (finger, time) == ("ring", pytest.approx(2.2, abs=1e-9))
    assert largest["tip_position"][0] == 0.0  # exact: identical arrays subtract to 0


def test_rotation_vectors_and_the_angle_between_rotations():
    half = math.sqrt(0.5)
    v = golden.rotation_vector(np.array([[1.0, 0, 0, 0], [half, 0, 0, half], [-half, 0, -half, 0]]))
    assert v == pytest.approx(np.array([[0, 0, 0], [0, 0, math.pi / 2], [0, math.pi / 2, 0]]),
                              abs=1e-12)
    angle = golden.rotation_angle(np.array([[0, 0, 0.3], [1e-6, 0, 0]]),
                                  np.array([[0, 0, 0.1], [0, 0, 0]]))
    assert angle == pytest.approx([0.2, 1e-6], rel=1e-9)


def test_a_trace_survives_its_file(tmp_path):
    trace = _trace()
    path = tmp_path / "t.npz"
    golden.save(trace, path)
    again = golden.load(path)
    assert again.phases == trace.phases  # exact: the JSON round trip of floats
    assert again.switches == trace.switches
    assert again.meta == trace.meta
    assert compare(trace, again, tolerances={name: 1e-6 for name in TOLERANCES}) is None


def test_a_missing_golden_file_names_the_file_and_the_command(tmp_path):
    path = tmp_path / "block-adaptive.npz"
    with pytest.raises(golden.GoldenFileError, match="missing") as error:
        golden.load(path)
    assert str(path) in str(error.value) and golden.REGENERATE in str(error.value)


@pytest.mark.parametrize("damage", ["not a zip", "wrong format", "missing signal", "bad shape"])
def test_a_malformed_golden_file_names_the_file_and_the_command(tmp_path, damage):
    path = tmp_path / "cylinder-impedance.npz"
    golden.save(_trace(), path)
    if damage == "not a zip":
        path.write_bytes(b"this is not an npz file")
    else:
        with np.load(path) as data:
            arrays = dict(data)
        if damage == "wrong format":
            arrays["header"] = np.array(str(arrays["header"]).replace('"format": 1', '"format": 9'))
        elif damage == "missing signal":
            arrays.pop("normal_force")
        else:
            arrays["tip_position"] = arrays["tip_position"][:, :3]
        np.savez_compressed(path, **arrays)
    with pytest.raises(golden.GoldenFileError, match="malformed") as error:
        golden.load(path)
    assert str(path) in str(error.value) and golden.REGENERATE in str(error.value)


@pytest.mark.parametrize("experiment, strategy", golden.TRIALS)
def test_each_golden_file_is_small_and_records_its_run(experiment, strategy):
    path = GOLDEN_DIR / golden.file_name(experiment, strategy)
    trace = golden.load(path)
    assert path.stat().st_size < 100_000
    meta = trace.meta
    assert (meta["experiment"], meta["strategy"]) == (experiment, strategy)
    assert meta["scenario_file"] == f"diagrams/grasp_{experiment}.yaml"
    assert {"drake", "numpy", "python", "cpu"} <= set(meta["manifest"])
    assert trace.phases[0][0] == "approach" and trace.phases[-1][0] in ("success", "failed")


def test_the_golden_files_are_small_together():
    total = sum(GOLDEN_DIR.joinpath(golden.file_name(*trial)).stat().st_size
                for trial in golden.TRIALS)
    assert total < 500_000


def test_a_mutation_scales_the_scenario_fields_it_names():
    plain = golden.scenario_for("cylinder", "impedance")
    mutated = golden.scenario_for("cylinder", "impedance", golden._parse_scale(
        ["controller.stiffness_n_m=1.1", "faults.friction_scale=0.9"]))
    assert plain.tactile.ideal and mutated.tactile.ideal
    assert mutated.strategy == "impedance" and mutated.object == "cylinder_d40_h200"
    assert mutated.controller.stiffness_n_m == pytest.approx(
        1.1 * plain.controller.stiffness_n_m, rel=1e-12)
    assert mutated.faults.friction_scale == pytest.approx(0.9, rel=1e-12)
    with pytest.raises(ValueError, match="controller.stifness"):
        golden.scenario_for("cylinder", "impedance", {"controller.stifness": 1.1})
    with pytest.raises(ValueError, match="FIELD=FACTOR"):
        golden._parse_scale(["controller.stiffness_n_m"])


def test_the_command_names_a_missing_golden_file_or_an_unknown_trial(tmp_path, capsys):
    assert golden.main(["--check", str(tmp_path), "--only", "block/adaptive"]) == 2
    error = capsys.readouterr().err
    assert str(tmp_path / "block-adaptive.npz") in error and golden.REGENERATE in error
    assert golden.main(["--write", str(tmp_path), "--only", "block/force_coordination"]) == 2
    assert "not a golden trial" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())  # nothing simulated, nothing written
