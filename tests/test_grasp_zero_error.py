"""Every strategy at zero pose error, through the API and the command line, and the repetition
of each trial with the same scenario and seed (split from tests/test_grasp_trial.py so the two
files run in parallel).

The trials are simulated once (a module-scoped fixture) and shared by the tests that judge them.
"""

import contextlib
import io
import json

import pytest
from grasp_trials import trial_json

from adagrasp_drake.cli import main
from adagrasp_drake.paths import diagrams_dir

pytestmark = pytest.mark.slow  # every test here simulates for seconds, or shares a simulation

NOISY = {"location_sigma_mm": 0.5, "force_sigma_n": 0.01}
"""Tactile noise of the adaptive zero-error trial, so that its repetition exercises the seeding."""


def _zero_error_trial(strategy: str):
    return trial_json("sphere_finger", strategy,
                      tactile=NOISY if strategy == "adaptive" else None, dx_mm=0.0, dy_mm=0.0)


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


@pytest.mark.parametrize("strategy", ("impedance", "force_coordination", "adaptive"))
def test_every_strategy_succeeds_at_zero_error(zero_error, strategy):
    result = zero_error[strategy]
    assert result["success"], (result["failure_reason"], result["notes"])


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
