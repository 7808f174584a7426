"""A 10 % change of a finger gain or of the friction leaves the golden trajectory: the golden
comparison is tight enough to see it (tests/test_grasp_trial.py shows it loose enough to pass the
unchanged trials).

Each run is the cylinder's impedance baseline stopped at :data:`UNTIL`, 2 s into its first
pre-grasp (a prefix of the trial, compared with ``prefix=True``); the same prefix unchanged
follows the golden trace.
"""

from pathlib import Path

import pytest

from adagrasp_drake.sim import golden

pytestmark = pytest.mark.slow  # every test here simulates for seconds

GOLDEN_DIR = Path(__file__).parent / "golden"
EXPERIMENT = ("cylinder", "impedance")
"""Its pre-grasp presses each finger on the cylinder under the finger's impedance (the stiffness
sets the force) and pushes the cylinder on the table (the friction resists)."""
UNTIL = 3.0
"""Where the runs stop, s (the pre-grasp starts at 1.01 s; both mutations diverge in the index
finger by 2.2 s)."""

MUTATIONS = {
    "finger stiffness x1.1": ({"controller.stiffness_n_m": 1.1}, {"normal_force", "tip_position"}),
    "friction x0.9": ({"faults.friction_scale": 0.9}, {"normal_force"}),
}
"""Scale of the scenario fields, and the signals the divergence is expected first in."""


@pytest.fixture(scope="module")
def gold() -> golden.Trace:
    return golden.load(GOLDEN_DIR / golden.file_name(*EXPERIMENT))


def test_the_unchanged_prefix_follows_the_golden_trace(gold):
    result, trace = golden.run(*EXPERIMENT, until=UNTIL)
    assert result.failure_reason == "unfinished"
    assert trace.end == pytest.approx(UNTIL, abs=0.01)
    assert [name for name, _, _ in trace.phases] == ["approach", "pregrasp"]
    assert golden.compare(gold, trace, prefix=True) is None


@pytest.mark.parametrize("mutation", list(MUTATIONS))
def test_a_10_percent_mutation_leaves_the_golden_trajectory(gold, mutation):
    scale, signals = MUTATIONS[mutation]
    _, trace = golden.run(*EXPERIMENT, scale=scale, until=UNTIL)
    divergence = golden.compare(gold, trace, prefix=True)
    assert divergence is not None, f"{mutation} followed the golden trace to t = {UNTIL} s"
    print(f"{mutation}: {divergence}")
    assert divergence.signal in signals, str(divergence)
    assert divergence.phase == "pregrasp" and divergence.time < UNTIL
    assert divergence.tolerance == golden.TOLERANCES[divergence.signal]
