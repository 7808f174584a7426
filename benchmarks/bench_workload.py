"""The frozen workload that speed figures are measured on, and the check that a change keeps each
trial's outcome.

``benchmarks/workload.json`` holds the 48 trials of ``diagrams/campaign_quick.yaml`` as they were
planned on 2026-12-17 (each trial's key and whole scenario: a later change of the planner or of
the scenario's defaults does not change them) and, once recorded, each trial's outcome (status,
success, failure reason) and wall time.

Run by hand from the checkout:

* ``python benchmarks/bench_workload.py --freeze``: plan the campaign again and write the trial
  list (refuses to overwrite one that holds outcomes).
* ``python benchmarks/bench_workload.py --record [--workers 2]``: run every trial and store its
  outcome and wall time in the file.
* ``python benchmarks/bench_workload.py [--workers 2] [--first N]``: run the trials (or the first
  ``N``) and print, per trial and in all, the recorded and the new outcome and wall time; a trial
  whose status, success or failure reason changed is listed, and the exit code is 1.
  ``--one-per-cell``: the 24 trials of index 0 (every object, range and strategy once).
  ``--set SECTION.FIELD=VALUE``: run the frozen trials with that scenario field changed (a
  changed default: the frozen scenarios hold every field as it was), say
  ``--set controller.approach_speed_mm_s=8``; ``--out FILE``: also write the trial list with this
  run's outcomes there, for ``--compare``.
* ``python benchmarks/bench_workload.py --compare BEFORE.json AFTER.json``: two recordings (say,
  the code before a change recording in a worktree of its own while this one records beside it,
  on the same machine at the same time) side by side, trial by trial.
"""

import argparse
import json
import os
import sys
import time
from pathlib import Path

from adagrasp_drake.campaign.execution import LocalPool
from adagrasp_drake.campaign.plan import TrialSpec, load_campaign, plan_trials
from adagrasp_drake.campaign.worker import DEFAULT_RUNNER
from adagrasp_drake.files import write_atomically
from adagrasp_drake.paths import diagrams_dir
from adagrasp_drake.sim.config_data import plain_data
from adagrasp_drake.sim.scenario import scenario_from_data

WORKLOAD = Path(__file__).resolve().parent / "workload.json"
TIME_LIMIT_S = 900.0
OUTCOME = ("status", "success", "failure_reason")


def freeze() -> None:
    """Write today's plan of the quick campaign as the trial list."""
    if WORKLOAD.is_file() and any("outcome" in t for t in json.loads(WORKLOAD.read_text())):
        raise SystemExit(f"{WORKLOAD} holds recorded outcomes; remove it first to freeze anew")
    specs = plan_trials(load_campaign(diagrams_dir() / "campaign_quick.yaml"))
    trials = [{"key": s.key, "object": s.object, "error_range": s.error_range,
               "index": s.index, "strategy": s.strategy, "scenario": plain_data(s.scenario)}
              for s in specs]
    write_atomically({WORKLOAD: (json.dumps(trials, indent=1) + "\n").encode()})
    print(f"{len(trials)} trials written to {WORKLOAD}")


def run(trials: list[dict], workers: int) -> dict[str, dict]:
    """Each trial's outcome and wall time, run on a local pool of ``workers`` processes."""
    specs = [TrialSpec(t["key"], t["object"], t["error_range"], t["index"], t["strategy"],
                       scenario_from_data(t["scenario"])) for t in trials]
    pool = LocalPool(workers)
    outcomes = {}
    try:
        for row in pool.rows(specs, "workload", TIME_LIMIT_S, runner=DEFAULT_RUNNER):
            outcomes[row.key] = {"status": row.status, "success": row.success,
                                 "failure_reason": row.failure_reason,
                                 "wall_s": round(row.wall_time_s, 2),
                                 "sim_s": row.sim_time_s}
            print(f"  {row.key:<48} {row.status:<8} {str(row.failure_reason):<22} "
                  f"{row.wall_time_s:7.1f} s", flush=True)
    finally:
        pool.close()
    return outcomes


def with_fields(scenario: dict, settings: list[str]) -> dict:
    """``scenario`` (plain data) with each ``SECTION.FIELD=VALUE`` of ``settings`` set (the value
    parsed as a number); raises SystemExit naming a setting that is malformed or names no field."""
    scenario = json.loads(json.dumps(scenario))
    for setting in settings:
        path, _, value = setting.partition("=")
        section, _, name = path.partition(".")
        try:
            number = float(value)
        except ValueError:
            raise SystemExit(f"--set {setting}: the value must be a number") from None
        if not isinstance(scenario.get(section), dict) or name not in scenario[section]:
            raise SystemExit(f"--set {setting}: no scenario field {path!r}")
        scenario[section][name] = number
    return scenario


def compare(old: list[dict], new: list[dict]) -> int:
    """Print the outcomes and wall times of two recordings side by side; 1 if an outcome
    differs."""
    before = {t["key"]: t["outcome"] for t in old if "outcome" in t}
    after = {t["key"]: t["outcome"] for t in new if "outcome" in t}
    keys = [k for k in before if k in after]
    if not keys:
        raise SystemExit("the two files have no recorded trial in common")
    print(f"{'trial':<46}{'before':>24}{'after':>24}")
    for key in keys:
        b, a = before[key], after[key]
        cells = [f"{str(o['failure_reason'] or 'success')[:14]:>15} {o['wall_s']:6.1f} s"
                 for o in (b, a)]
        mark = "" if all(b[k] == a[k] for k in OUTCOME) else "  CHANGED"
        print(f"{key:<46}{cells[0]:>24}{cells[1]:>24}{mark}")
    mean = [sum(o[k]["wall_s"] for k in keys) / len(keys) for o in (before, after)]
    sim = [sum(o[k]["sim_s"] or 0.0 for k in keys) / len(keys) for o in (before, after)]
    print(f"{'mean wall time per trial':<46}{mean[0]:>22.1f} s{mean[1]:>22.1f} s"
          f"   ratio {mean[0] / mean[1]:.2f}")
    print(f"{'mean simulated time per trial':<46}{sim[0]:>22.1f} s{sim[1]:>22.1f} s")
    print(f"{'successes':<46}{sum(before[k]['success'] for k in keys):>24}"
          f"{sum(after[k]['success'] for k in keys):>24}")
    changed = [k for k in keys if any(before[k][f] != after[k][f] for f in OUTCOME)]
    print(f"{len(changed)} of {len(keys)} outcomes changed")
    return 1 if changed else 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--freeze", action="store_true")
    parser.add_argument("--record", action="store_true")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--first", type=int, default=None)
    parser.add_argument("--one-per-cell", action="store_true",
                        help="only the first trial of each object, range and strategy (24)")
    parser.add_argument("--set", action="append", default=[], metavar="SECTION.FIELD=VALUE",
                        help="run the frozen trials with this scenario field changed")
    parser.add_argument("--out", type=Path, metavar="FILE",
                        help="also write the trial list with this run's outcomes here")
    parser.add_argument("--compare", nargs=2, metavar=("BEFORE", "AFTER"),
                        help="two recorded copies of workload.json: print them side by side")
    args = parser.parse_args()
    if args.freeze:
        freeze()
        return 0
    if args.compare:
        return compare(*(json.loads(Path(f).read_text()) for f in args.compare))
    trials = json.loads(WORKLOAD.read_text())
    chosen = [t for t in trials if t["index"] == 0] if args.one_per_cell else trials
    chosen = chosen[:args.first] if args.first else chosen
    if args.set and args.record:
        raise SystemExit("--record stores the frozen scenarios' outcomes: not with --set")
    runs = [dict(t, scenario=with_fields(t["scenario"], args.set)) for t in chosen]
    print(f"{len(chosen)} trials of {WORKLOAD.name}, {args.workers} workers, "
          f"{os.cpu_count()} cores" + "".join(f", {s}" for s in args.set))
    start = time.perf_counter()
    outcomes = run(runs, args.workers)
    wall = time.perf_counter() - start
    if args.out:
        written = [dict(t, outcome=outcomes[t["key"]]) for t in runs]
        write_atomically({args.out: (json.dumps(written, indent=1) + "\n").encode()})
    if args.record:
        for trial in trials:
            if trial["key"] in outcomes:
                trial["outcome"] = outcomes[trial["key"]]
        write_atomically({WORKLOAD: (json.dumps(trials, indent=1) + "\n").encode()})
    recorded = [t for t in chosen if "outcome" in t]
    changed = [t["key"] for t in recorded
               if any(t["outcome"][k] != outcomes[t["key"]][k] for k in OUTCOME)]
    mean_new = sum(o["wall_s"] for o in outcomes.values()) / len(outcomes)
    print(f"\n{'':<34}{'recorded':>12}{'this run':>12}")
    if recorded and not args.record:
        mean_old = sum(t["outcome"]["wall_s"] for t in recorded) / len(recorded)
        print(f"{'mean wall time per trial, s':<34}{mean_old:>12.1f}{mean_new:>12.1f}")
    else:
        print(f"{'mean wall time per trial, s':<34}{'':>12}{mean_new:>12.1f}")
    print(f"{'trials per minute':<34}{'':>12}{60.0 * len(outcomes) / wall:>12.2f}")
    successes = sum(o["success"] for o in outcomes.values())
    print(f"{'successes':<34}{'':>12}{successes:>9}/{len(outcomes)}")
    for key in changed:
        old = next(t["outcome"] for t in recorded if t["key"] == key)
        print(f"CHANGED {key}: {[old[k] for k in OUTCOME]} -> "
              f"{[outcomes[key][k] for k in OUTCOME]}")
    return 1 if changed else 0


if __name__ == "__main__":
    sys.exit(main())
