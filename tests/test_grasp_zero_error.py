"""Every strategy at zero pose error, through the API and the command line, and the repetition
of each trial with the same scenario and seed (split from tests/test_grasp_trial.py so the two
files run in parallel).

The trials are simulated once (a module-scoped fixture) and shared by the tests that judge them;
a repetition simulates again the first :data:`PREFIX_S` of a trial.
"""

import contextlib
import io
import json

import numpy as np
import pytest
from grasp_trials import experiment_scenario

from adagrasp_drake.cli import main
from adagrasp_drake.paths import diagrams_dir
from adagrasp_drake.sim.trial import run_trial, simulate_trial

pytestmark = pytest.mark.slow  # every test here simulates for seconds, or shares a simulation

NOISY = {"location_sigma_mm": 0.5, "force_sigma_n": 0.01}
"""Tactile noise of the adaptive zero-error trial, so that its repetition exercises the seeding."""


PREFIX_S = 5.0
"""How much of a zero-error trial a repetition simulates, s: the approach (to about 1 s) and the
pre-grasp's first contacts (force coordination: the fingers touch from about 3.2 s to 4.5 s)."""


def _zero_error_scenario(strategy: str):
    return experiment_scenario("sphere_finger", strategy,
                               tactile=NOISY if strategy == "adaptive" else None,
                               dx_mm=0.0, dy_mm=0.0)


@pytest.fixture(scope="module")
def zero_error(tmp_path_factory):
    """Each strategy at zero error: the impedance and force-coordination ones through the API,
    with their logs; the adaptive one, with tactile noise, through the command line, with its
    JSON, figure and replay."""
    results, logs = {}, {}
    for strategy in ("impedance", "force_coordination"):
        result, logs[strategy] = run_trial(_zero_error_scenario(strategy))
        results[strategy] = result.to_json()
    folder = tmp_path_factory.mktemp("cli")
    noisy = folder / "grasp_sphere_finger_noisy.yaml"
    noisy.write_text((diagrams_dir() / "grasp_sphere_finger.yaml").read_text()
                     + f"tactile: {json.dumps(NOISY)}\n")
    out = {"plot": folder / "trial.png", "html": folder / "trial.html"}
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        code = main(["grasp", str(noisy), "--strategy", "adaptive", "--dx-mm", "0", "--dy-mm",
                     "0", "--json", "--plot", str(out["plot"]), "--html", str(out["html"])])
    assert code == 0
    results["adaptive"] = json.loads(buffer.getvalue())
    results["files"], results["logs"] = out, logs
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


def test_the_command_line_runs_the_scenario_the_api_builds_from_the_same_file_and_flags(
        zero_error):
    """The command line's trial (the fixture's, with tactile noise) ran exactly the scenario,
    rule, plan and models that the API's scenario of the same file and flags names: their
    identities agree. That the same scenario and seed then give the same result, through the
    command line too, is the replay's test (tests/test_campaign.py: a stored adaptive trial
    simulated again by ``adagrasp replay``) and the repetitions below."""
    from adagrasp_drake.sim.identity import scenario_identity

    assert zero_error["adaptive"]["manifest"]["identity"] == scenario_identity(
        _zero_error_scenario("adaptive"))


@pytest.mark.parametrize("strategy", ("impedance", "force_coordination"))
def test_the_same_scenario_and_seed_give_the_same_trajectory(zero_error, strategy):
    """A fresh run of the first PREFIX_S of the trial retraces the fixture's whole one, the
    contacts and sensed forces of the pre-grasp included."""
    prefix = simulate_trial(_zero_error_scenario(strategy), until=PREFIX_S).log
    whole = zero_error["logs"][strategy]
    assert prefix.t[-1] == pytest.approx(PREFIX_S)
    assert prefix["in_contact"].any(), "no contact in the prefix: lengthen PREFIX_S"
    n = len(prefix.t)
    # exact: the same scenario and seed through the same code in one process
    np.testing.assert_array_equal(prefix.t, whole.t[:n])
    for name, values in whole.signals.items():
        np.testing.assert_array_equal(prefix[name], values[:n], err_msg=name)
