"""Shared by the experiment examples: run a scenario under two strategies and print both."""

from adagrasp_drake.paths import diagrams_dir
from adagrasp_drake.sim.scenario import load_scenario
from adagrasp_drake.sim.trial import run_trial


def compare(name: str, baseline: str) -> None:
    """Run ``diagrams/grasp_{name}.yaml`` with ``baseline`` and with ``adaptive``; print a table."""
    print(f"{'strategy':<20} {'result':<18} {'estimate (mm, deg)':<26} {'compensation':<13} "
          f"{'lift mm':>8} {'push mm':>8} {'final dQ':>9}")
    for strategy in (baseline, "adaptive"):
        scenario = load_scenario(diagrams_dir() / f"grasp_{name}.yaml")
        scenario.strategy = strategy
        result, _ = run_trial(scenario)
        e = result.estimated_error
        estimate = "-" if e is None else ", ".join(
            "n/a" if v is None else f"{v:+.1f}" for v in (e["dx_mm"], e["dy_mm"], e["dtheta_deg"]))
        outcome = "success" if result.success else result.failure_reason
        dq = "-" if result.final_dq is None else f"{result.final_dq:+.3f}"
        print(f"{strategy:<20} {outcome:<18} {estimate:<26} {result.compensation:<13} "
              f"{result.object_lift_mm:>8.1f} {result.pregrasp_object_shift_mm:>8.2f} {dq:>9}")
