"""The paper's four experiments under the default (realistic) sensing: outcome, decisions,
estimates and pushes of the adaptive strategy and of the experiment's baseline (issue 18, item 7).

Run by hand: ``python benchmarks/bench_experiments.py [--seeds 3] [--workers 2] [--ideal]
[--out FILE.json] [--table FILE.json]``. Each ``diagrams/grasp_{name}.yaml`` runs under its
baseline and under ``adaptive`` with noise seeds 0 .. seeds-1 (``--ideal``: the noise-free sensor,
one seed). Prints one row per trial and per experiment and strategy the success count and the
first estimate's mean (max) error against the truth. The outcomes do not depend on the machine;
the wall times do.
"""

import argparse
import json
import os
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
from bench_random_poses import estimate_error, run_all

from adagrasp_drake.campaign.plan import TrialSpec
from adagrasp_drake.files import write_atomically
from adagrasp_drake.paths import diagrams_dir
from adagrasp_drake.sim.scenario import load_scenario

BASELINES = {"sphere_finger": "force_coordination", "sphere_arm": "force_coordination",
             "cylinder": "impedance", "block": "impedance"}
"""Each experiment (``diagrams/grasp_{name}.yaml``) and the baseline the paper compares it with."""


def specs(seeds: int, ideal: bool) -> list[TrialSpec]:
    """One trial per experiment, strategy and seed."""
    out = []
    for name, baseline in BASELINES.items():
        for strategy in (baseline, "adaptive"):
            for seed in range(seeds):
                scenario = load_scenario(diagrams_dir() / f"grasp_{name}.yaml")
                scenario.strategy, scenario.seed = strategy, seed
                scenario.tactile.ideal = ideal
                out.append(TrialSpec(f"{name}/{strategy}/{seed}", scenario.object, name, seed,
                                     strategy, scenario.validate()))
    return out


def row_text(key: str, row: dict) -> str:
    """One trial: outcome, decisions, first estimate (mm, deg), its error, push."""
    result = row["result"] or {}
    outcome = "success" if row["success"] else str(row["failure_reason"])
    first = (result.get("estimates") or [None])[0]
    estimate = "-" if first is None else ", ".join(
        "-" if v is None else f"{v:+.1f}" for v in (first["dx_mm"], first["dy_mm"],
                                                    first["dtheta_deg"]))
    position, angle = estimate_error(result) if result else (None, None)
    error = ", ".join(([] if position is None else [f"{position:.2f} mm"])
                      + ([] if angle is None else [f"{angle:.2f} deg"])) or "-"
    decisions = "/".join(result.get("decisions") or []) or "-"
    push = result.get("pregrasp_object_shift_mm")
    return (f"  {key:<34} {outcome:<18} {decisions:<22} {estimate:<22} {error:<20} "
            f"{'-' if push is None else f'{push:.2f}':>6} mm")


def summary(rows: dict[str, dict]) -> str:
    """Per experiment and strategy: successes, failure reasons, first-estimate error."""
    lines = [f"{'experiment':<16}{'strategy':<20}{'success':>8}  {'failures':<30}"
             f"{'estimate mm':>16}{'angle deg':>16}"]

    def mean_max(values):
        values = [v for v in values if v is not None]
        return f"{np.mean(values):.2f} ({max(values):.2f})" if values else "-"

    for name, baseline in BASELINES.items():
        for strategy in (baseline, "adaptive"):
            chosen = [r for key, r in rows.items() if key.startswith(f"{name}/{strategy}/")]
            wins = sum(r["success"] for r in chosen)
            reasons = Counter(r["failure_reason"] for r in chosen if not r["success"])
            errors = [estimate_error(r["result"]) for r in chosen if r["result"]]
            failures = ", ".join(f"{k} {v}" for k, v in sorted(reasons.items())) or "-"
            lines.append(f"{name:<16}{strategy:<20}{wins:>4}/{len(chosen):<3}  {failures:<30}"
                         f"{mean_max(e[0] for e in errors):>16}"
                         f"{mean_max(e[1] for e in errors):>16}")
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3, help="noise seeds per trial")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--ideal", action="store_true", help="the noise-free sensor (one seed)")
    parser.add_argument("--out", type=Path, help="write every trial's row here (JSON)")
    parser.add_argument("--table", type=Path, metavar="FILE.json",
                        help="print the tables of an --out file again, running nothing")
    args = parser.parse_args()
    if args.seeds < 1 or args.workers < 1:
        parser.error("--seeds and --workers must be at least 1")
    if args.table:
        rows = json.loads(args.table.read_text())["rows"]
    else:
        todo = specs(1 if args.ideal else args.seeds, args.ideal)
        print(f"{len(todo)} trials ({'ideal' if args.ideal else 'default'} sensing), "
              f"{args.workers} workers, {os.cpu_count()} cores", flush=True)
        start = time.perf_counter()
        rows = run_all(todo, args.workers, "experiments")
        print(f"{len(todo)} trials in {time.perf_counter() - start:.0f} s wall\n")
        if args.out:
            write_atomically({args.out: (json.dumps({"ideal": args.ideal, "rows": rows},
                                                    indent=1) + "\n").encode()})
    print(f"  {'trial':<34} {'result':<18} {'decisions':<22} {'first estimate':<22} "
          f"{'its error':<20} {'push':>9}")
    for key, row in rows.items():
        print(row_text(key, row))
    print()
    print(summary(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
