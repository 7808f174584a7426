"""The adaptive grasp end to end: the paper's four experiments, their baselines, zero error.

Each trial is simulated once (module-scoped fixtures) and shared by the tests that judge it.
"""

import contextlib
import io
import json
import math
from pathlib import Path

import pytest

from adagrasp_drake import objects
from adagrasp_drake.cli import main
from adagrasp_drake.compensation import decide, rule_for
from adagrasp_drake.paths import diagrams_dir
from adagrasp_drake.pose import PoseError
from adagrasp_drake.scenario import load_scenario
from adagrasp_drake.trial import run_trial

pytestmark = pytest.mark.slow  # every test here simulates for seconds, or shares a simulation

EXPERIMENTS = ("sphere_finger", "sphere_arm", "cylinder", "block")
"""``diagrams/grasp_{name}.yaml``."""
BASELINE = {"sphere_finger": "force_coordination", "sphere_arm": "force_coordination",
            "cylinder": "impedance", "block": "impedance"}
"""The baseline the paper compares each experiment with."""
SHIFT_LIMIT_MM = {"sphere_finger": 3.0, "sphere_arm": 3.0, "cylinder": 1.0, "block": 1.0}


NOISY = {"location_sigma_mm": 0.5, "force_sigma_n": 0.01}
"""Tactile noise of the adaptive zero-error trial, so that its repetition exercises the seeding."""


def _trial(name: str, strategy: str, *, tactile=None, **pose_error):
    scenario = load_scenario(diagrams_dir() / f"grasp_{name}.yaml")
    scenario.strategy = strategy
    for field, value in pose_error.items():
        setattr(scenario.pose_error, field, value)
    for field, value in (tactile or {}).items():
        setattr(scenario.tactile, field, value)
    result, _ = run_trial(scenario)
    return result.to_json()


def _zero_error_trial(strategy: str):
    return _trial("sphere_finger", strategy, tactile=NOISY if strategy == "adaptive" else None,
                  dx_mm=0.0, dy_mm=0.0)


@pytest.fixture(scope="module")
def adaptive():
    return {name: _trial(name, "adaptive") for name in EXPERIMENTS}


@pytest.fixture(scope="module")
def baseline():
    return {name: _trial(name, BASELINE[name]) for name in ("sphere_finger", "cylinder", "block")}


@pytest.fixture(scope="module")
def zero_error(tmp_path_factory):
    """Each strategy at zero error (the adaptive one with tactile noise); the impedance one
    through the command line, with its JSON, figure and replay."""
    results = {strategy: _zero_error_trial(strategy)
               for strategy in ("force_coordination", "adaptive")}
    folder = tmp_path_factory.mktemp("cli")
    out = {"plot": folder / "trial.png", "html": folder / "trial.html"}
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        code = main(["grasp", str(diagrams_dir() / "grasp_sphere_finger.yaml"), "--strategy",
                     "impedance", "--dx-mm", "0", "--dy-mm", "0", "--json",
                     "--plot", str(out["plot"]), "--html", str(out["html"])])
    assert code == 0
    results["impedance"] = json.loads(buffer.getvalue())
    results["files"] = out
    return results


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


@pytest.mark.parametrize("name", ("sphere_finger", "cylinder", "block"))
def test_a_failed_baseline_names_its_failure(baseline, name):
    result = baseline[name]
    if not result["success"]:
        assert result["failure_reason"] in ("no_force_closure", "slipped", "dropped", "tipped",
                                            "palm_contact", "no_contact", "no_grasp")
    assert result["estimated_error"] is None
    assert result["compensation"] == "none"


@pytest.mark.parametrize("strategy", ("impedance", "force_coordination", "adaptive"))
def test_every_strategy_succeeds_at_zero_error(zero_error, strategy):
    result = zero_error[strategy]
    assert result["success"], (result["failure_reason"], result["notes"])


def test_the_result_is_plain_json_with_every_field(adaptive):
    result = adaptive["sphere_finger"]
    text = json.dumps(result)
    assert json.loads(text) == result  # exact: JSON writes floats as their round-trip repr
    for field in ("object", "strategy", "true_error", "estimated_error", "compensation",
                  "success", "failure_reason", "final_dq", "fingers_in_contact",
                  "object_lift_mm", "pregrasp_object_shift_mm", "phases", "palm_contact",
                  "sim_time_s", "wall_time_s", "real_time_factor"):
        assert field in result
    for phase in result["phases"]:
        assert phase["start"] <= phase["end"]
    assert result["sim_time_s"] == pytest.approx(result["phases"][-1]["end"], abs=0.02)


def test_the_committed_diagram_graph_matches_the_code():
    from adagrasp_drake.diagram import graph_text

    committed = Path(diagrams_dir() / "grasp_diagram.dot").read_text()
    assert graph_text() == committed, "run `adagrasp diagram` and commit diagrams/grasp_diagram.dot"


def test_the_command_line_writes_the_figure_and_the_replay(zero_error):
    plot, html = zero_error["files"]["plot"], zero_error["files"]["html"]
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = html.read_text()
    assert "<html" in text.lower() and len(text) > 100_000


@pytest.mark.parametrize("strategy", ("impedance", "force_coordination", "adaptive"))
def test_the_same_scenario_and_seed_give_the_same_result(zero_error, strategy):
    """A fresh run against the fixture's (the impedance one ran through the command line with a
    replay recording, the adaptive one with tactile noise)."""
    again = _zero_error_trial(strategy)
    first = dict(zero_error[strategy])
    for volatile in ("wall_time_s", "real_time_factor"):
        first.pop(volatile)
        again.pop(volatile)
    # exact: the same scenario and seed through the same code in one process (the CLI's JSON
    # parses back to the same floats)
    assert again == first
