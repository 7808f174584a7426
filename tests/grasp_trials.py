"""The paper's four experiments as the trial tests run them (shared by their test files)."""

from adagrasp_drake.sim import golden
from adagrasp_drake.paths import diagrams_dir
from adagrasp_drake.sim.scenario import load_scenario
from adagrasp_drake.sim.trial import simulate_trial

EXPERIMENTS = ("sphere_finger", "sphere_arm", "cylinder", "block")
"""``diagrams/grasp_{name}.yaml``."""
BASELINE = {"sphere_finger": "force_coordination", "sphere_arm": "force_coordination",
            "cylinder": "impedance", "block": "impedance"}
"""The baseline the paper compares each experiment with."""


def experiment_scenario(name: str, strategy: str, *, tactile=None, **pose_error):
    """``diagrams/grasp_{name}.yaml`` under ``strategy``, with the pose error and tactile
    settings given."""
    scenario = load_scenario(diagrams_dir() / f"grasp_{name}.yaml")
    scenario.strategy = strategy
    for field, value in pose_error.items():
        setattr(scenario.pose_error, field, value)
    for field, value in (tactile or {}).items():
        setattr(scenario.tactile, field, value)
    return scenario


def golden_trial(name: str, strategy: str) -> tuple[dict, golden.Trace]:
    """A golden trial as it stands in the scenario file: its JSON result and its trace."""
    finished = simulate_trial(golden.scenario_for(name, strategy))
    return finished.result.to_json(), golden.trace_of(finished)
