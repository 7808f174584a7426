"""The adaptive grasp end to end: the paper's four experiments and their baselines, each also
against its golden trajectory (``tests/golden/``). The zero-error trials are in
tests/test_grasp_zero_error.py (the two files run in parallel).

Each trial is simulated once (module-scoped fixtures) and shared by the tests that judge it.
"""

import json
import math
from pathlib import Path

import pytest
from grasp_trials import BASELINE, EXPERIMENTS, golden_trial

from adagrasp_drake import objects

from adagrasp_drake.sim import golden
from adagrasp_drake.grasp.compensation import decide, rule_for
from adagrasp_drake.paths import diagrams_dir
from adagrasp_drake.objects.pose import PoseError

pytestmark = pytest.mark.slow  # every test here simulates for seconds, or shares a simulation

SHIFT_LIMIT_MM = {"sphere_finger": 3.0, "sphere_arm": 3.0, "cylinder": 1.0, "block": 1.0}
GOLDEN_DIR = Path(__file__).parent / "golden"


@pytest.fixture(scope="module")
def adaptive_trials():
    """name -> (JSON result, golden-comparable trace) of the adaptive trial."""
    return {name: golden_trial(name, "adaptive") for name in EXPERIMENTS}


@pytest.fixture(scope="module")
def baseline_trials():
    """name -> (JSON result, trace) of the experiment's baseline trial."""
    return {name: golden_trial(name, BASELINE[name]) for name in EXPERIMENTS}


@pytest.fixture(scope="module")
def adaptive(adaptive_trials):
    return {name: result for name, (result, _) in adaptive_trials.items()}


@pytest.fixture(scope="module")
def baseline(baseline_trials):
    return {name: result for name, (result, _) in baseline_trials.items()}


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_the_adaptive_grasp_succeeds_in_each_paper_experiment(adaptive, name):
    result = adaptive[name]
    assert result["success"], (result["failure_reason"], result["notes"])
    assert result["object_lift_mm"] > 90.0
    assert result["final_dq"] < 0.0
    assert not result["palm_contact"]
    assert [p["name"] for p in result["phases"]][-1] == "success"


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_the_estimate_is_within_3_mm_and_4_degrees_of_the_truth(adaptive, name):
    result = adaptive[name]
    true, estimated = result["true_error"], result["estimated_error"]
    assert estimated is not None
    assert math.hypot(estimated["dx_mm"] - true["dx_mm"], estimated["dy_mm"] - true["dy_mm"]) < 3.0
    assert abs(estimated["dtheta_deg"] - true["dtheta_deg"]) < 4.0


JSON_HALF_DIGIT = 0.0005
"""Half the last digit of an estimate in the JSON (0.001 mm, 0.001 degrees)."""


def _rule_actions(obj, estimate: dict) -> set[str]:
    """The rule's actions for every error the JSON ``estimate`` may stand for: the supervisor
    decided on the unrounded estimate, within half a last digit of the written one (a null
    component is 0). One action unless a rule threshold lies within that rounding."""
    rule = rule_for(obj.name)
    around = [(0.0,) if v is None else (v - JSON_HALF_DIGIT, v, v + JSON_HALF_DIGIT)
              for v in (estimate["dx_mm"], estimate["dy_mm"], estimate["dtheta_deg"])]
    return {decide(rule, PoseError.from_user(dx, dy, dtheta), rotating=obj.rotating).action
            for dx in around[0] for dy in around[1] for dtheta in around[2]}


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_the_compensation_is_the_one_the_rule_chooses_for_the_first_estimate(adaptive, name):
    result = adaptive[name]
    obj = objects.get(result["object"])
    # the JSON rounds the estimate: an estimate within that rounding of a threshold may go
    # either way; elsewhere the rule's one action
    assert result["decisions"][0] in _rule_actions(obj, result["estimates"][0])
    expected = {"none": "none", "fingers": "finger", "arm": "arm"}[result["decisions"][0]]
    assert result["compensation"] == expected


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_the_coordinated_pregrasp_barely_moves_the_object(adaptive, name):
    assert adaptive[name]["pregrasp_object_shift_mm"] < SHIFT_LIMIT_MM[name]


@pytest.mark.parametrize("name", ("cylinder", "block"))
def test_impedance_pushes_the_object_further_than_force_coordination(adaptive, baseline, name):
    assert (baseline[name]["pregrasp_object_shift_mm"]
            > adaptive[name]["pregrasp_object_shift_mm"])


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_a_failed_baseline_names_its_failure(baseline, name):
    result = baseline[name]
    if not result["success"]:
        assert result["failure_reason"] in ("pushed", "no_force_closure", "slipped", "dropped",
                                            "tipped",
                                            "palm_contact", "no_contact", "no_grasp")
    assert result["estimated_error"] is None
    assert result["compensation"] == "none"


def test_the_result_is_plain_json_with_every_field(adaptive):
    result = adaptive["sphere_finger"]
    text = json.dumps(result)
    assert json.loads(text) == result  # exact: JSON writes floats as their round-trip repr
    for field in ("object", "strategy", "true_error", "estimated_error", "compensation",
                  "success", "failure_reason", "final_dq", "fingers_in_contact",
                  "object_lift_mm", "pregrasp_object_shift_mm", "phases", "palm_contact",
                  "sim_time_s", "wall_time_s", "real_time_factor", "notes", "manifest"):
        assert field in result
    identity = result["manifest"]["identity"]
    assert set(identity) == {"scenario", "rule", "plan", "models", "package", "digest"}
    for phase in result["phases"]:
        assert phase["start"] <= phase["end"]
    assert result["sim_time_s"] == pytest.approx(result["phases"][-1]["end"], abs=0.02)


def test_the_committed_diagram_graph_matches_the_code():
    from adagrasp_drake.sim.diagram import graph_text

    committed = Path(diagrams_dir() / "grasp_diagram.dot").read_text()
    assert graph_text() == committed, "run `adagrasp diagram` and commit diagrams/grasp_diagram.dot"


def test_the_golden_trials_are_the_experiments_and_their_two_strategies():
    assert set(golden.TRIALS) == ({(name, "adaptive") for name in EXPERIMENTS}
                                  | {(name, BASELINE[name]) for name in EXPERIMENTS})


@pytest.mark.parametrize("name, strategy", golden.TRIALS)
def test_the_trial_follows_its_golden_trajectory(request, name, strategy):
    """Object pose, fingertip positions and forces and state functions, phase by phase, within
    golden.TOLERANCES of the committed trace (wider in the phases of golden.PHASE_TOLERANCES;
    README, "Golden trajectories")."""
    trials = request.getfixturevalue("adaptive_trials" if strategy == "adaptive"
                                     else "baseline_trials")
    path = GOLDEN_DIR / golden.file_name(name, strategy)
    divergence = golden.compare(golden.load(path), trials[name][1],
                                tolerances=golden.tolerances_for(name, strategy))
    assert divergence is None, (
        f"{path.name}: {divergence}. Regenerate (`{golden.REGENERATE}`) only for an intended "
        f"change of physics, controller, strategy or model, and say so in the commit")
