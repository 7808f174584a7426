"""Campaign throughput: trials per minute with 1 and 2 local workers, and the paper campaign's
projected wall time.

Run by hand: ``python benchmarks/bench_campaign.py [--objects 2] [--trials 2]``. It runs the same
small campaign (the first ``--objects`` of ``diagrams/campaign_paper.yaml``, its small range only,
``--trials`` per cell, both strategies, the full trial sequence) once per worker count into a
fresh store, and prints a table: trials, wall time, trials per minute, the speed-up over one
worker, and the paper campaign (540 trials) projected from each rate. The projection assumes the
small range's trials are as long as the others', which the report's mean durations can check.
"""

import argparse
import os
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from adagrasp_drake.campaign.plan import load_campaign, object_ranges, plan_trials
from adagrasp_drake.campaign.execution import run_campaign
from adagrasp_drake.paths import diagrams_dir


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", type=int, default=2, help="objects of the paper campaign")
    parser.add_argument("--trials", type=int, default=2, help="trials per cell")
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    args = parser.parse_args()
    paper = load_campaign(diagrams_dir() / "campaign_paper.yaml")
    names = paper.objects[:args.objects]
    small = [object_ranges(n, paper)[0] for n in names]
    config = replace(paper, objects=names, trials_per_cell=args.trials,
                     ranges=[replace(small[0], shift_max_mm=min(r.shift_max_mm for r in small))])
    total = len(plan_trials(paper))
    print(f"campaign: {', '.join(names)}; range {config.ranges[0].shift_min_mm:g}-"
          f"{config.ranges[0].shift_max_mm:g} mm; {len(plan_trials(config))} trials; "
          f"{os.cpu_count()} cores")
    print(f"{'workers':>7} {'trials':>6} {'wall s':>8} {'trials/min':>10} {'speed-up':>8} "
          f"{'paper campaign h':>16}")
    base = None
    for workers in args.workers:
        with tempfile.TemporaryDirectory() as folder:
            start = time.perf_counter()
            run = run_campaign(config, Path(folder) / "bench.sqlite", workers=workers,
                               progress=False)
            wall = time.perf_counter() - start
        rate = 60.0 * run.ran / wall
        base = base or rate
        print(f"{workers:>7} {run.ran:>6} {wall:>8.1f} {rate:>10.2f} {rate / base:>8.2f} "
              f"{total / rate / 60.0:>16.1f}")


if __name__ == "__main__":
    main()
