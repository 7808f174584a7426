"""Force coordination and the adaptive strategy on poses nobody chose: random shifts (and turns)
of six paper objects, per object the successes, failure reasons, compensations, first-estimate
errors and pre-grasp pushes (issue 18, item 5).

Run by hand: ``python benchmarks/bench_random_poses.py [--seed 0] [--per-object 5] [--workers 2]
[--ideal] [--out FILE.json]``. Each pose draws a shift whose length is uniform in 5-20 mm and whose
direction is uniform around the circle, and for a non-rotating body a turn uniform in ±20°;
both strategies meet the same poses and seeds (which also seed the sensor noise; ``--ideal``
switches it off).
The draws depend on the seed only, so the table is the same on any machine; the wall times are
not.
"""

import argparse
import json
import math
import os
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

from adagrasp_drake import objects
from adagrasp_drake.campaign.execution import LocalPool
from adagrasp_drake.campaign.plan import TrialSpec
from adagrasp_drake.campaign.report import estimate_errors
from adagrasp_drake.campaign.worker import DEFAULT_RUNNER
from adagrasp_drake.files import write_atomically
from adagrasp_drake.sim.scenario import Scenario
from adagrasp_drake.sim.scene import PoseErrorConfig

OBJECTS = ("sphere_d50", "sphere_d72", "cylinder_d40_h200", "cylinder_d50_h120",
           "cuboid_50x50x100", "frustum_d40_d70_h90")
"""Two spheres, two cylinders, a cuboid and a frustum of the paper's 15 (its cylinder_d35_h150
is left out: the arm does not reach its planned grasp, see issue 18, item 6)."""
STRATEGIES = ("force_coordination", "adaptive")
SHIFT_MM = (5.0, 20.0)
TURN_DEG = 20.0
TIME_LIMIT_S = 900.0


def draw_poses(seed: int, per_object: int) -> list[dict]:
    """``per_object`` random pose errors of each object (mm, degrees) and a trial seed each."""
    rng = np.random.default_rng(seed)
    poses = []
    for name in OBJECTS:
        rotating = objects.get(name).rotating
        for index in range(per_object):
            length = rng.uniform(*SHIFT_MM)
            direction = rng.uniform(0.0, 2.0 * math.pi)
            turn = 0.0 if rotating else rng.uniform(-TURN_DEG, TURN_DEG)
            poses.append({"object": name, "index": index,
                          "dx_mm": round(length * math.cos(direction), 3),
                          "dy_mm": round(length * math.sin(direction), 3),
                          "dtheta_deg": round(turn, 3),
                          "seed": int(rng.integers(0, 2**31 - 1))})
    return poses


def specs(poses: list[dict], ideal: bool = False) -> list[TrialSpec]:
    """One trial per pose and strategy (``ideal``: with the noise-free sensor)."""
    out = []
    for pose in poses:
        for strategy in STRATEGIES:
            scenario = Scenario(object=pose["object"], strategy=strategy, seed=pose["seed"],
                                pose_error=PoseErrorConfig(pose["dx_mm"], pose["dy_mm"],
                                                           pose["dtheta_deg"]))
            scenario.tactile.ideal = ideal
            key = f"{pose['object']}/{pose['index']}/{strategy}"
            out.append(TrialSpec(key, pose["object"], "random", pose["index"], strategy,
                                 scenario.validate()))
    return out


def estimate_error(result: dict) -> tuple[float | None, float | None]:
    """The first estimate's :func:`~adagrasp_drake.campaign.report.estimate_errors` against the
    true pose error: position (mm) and angle (degrees, modulo the body's symmetry), each None
    where it was not estimated."""
    if not result.get("estimates"):
        return None, None
    return estimate_errors(result["estimates"][0], result["true_error"],
                           objects.get(result["object"]).symmetry_period)


def table(rows: dict[str, dict]) -> str:
    """Per object and strategy: successes, failure reasons, compensations, mean (max)
    first-estimate errors and mean (max) pushes; then the totals."""
    lines = [f"{'object':<22}{'strategy':<20}{'success':>8}  {'failures':<64}{'compensation':<26}"
             f"{'estimate mm':>14}{'angle deg':>14}{'push mm':>14}"]

    def mean_max(values):
        values = [v for v in values if v is not None]
        return f"{np.mean(values):.2f} ({max(values):.2f})" if values else "-"

    for name in OBJECTS + ("all",):
        for strategy in STRATEGIES:
            chosen = [r for key, r in rows.items()
                      if key.endswith("/" + strategy) and (name == "all" or
                                                           key.startswith(name + "/"))]
            results = [r["result"] for r in chosen if r["result"] is not None]
            wins = sum(bool(r["success"]) for r in chosen)
            reasons = Counter(r["failure_reason"] for r in chosen if not r["success"])
            comps = Counter(r["compensation"] for r in results)
            errors = [estimate_error(r) for r in results]
            lines.append(
                f"{name:<22}{strategy:<20}{wins:>4}/{len(chosen):<3}  "
                f"{', '.join(f'{k} {v}' for k, v in sorted(reasons.items())) or '-':<64}"
                f"{', '.join(f'{k} {v}' for k, v in sorted(comps.items())):<26}"
                f"{mean_max(e[0] for e in errors):>14}{mean_max(e[1] for e in errors):>14}"
                f"{mean_max(r['pregrasp_object_shift_mm'] for r in results):>14}")
    return "\n".join(lines)


def run_all(todo: list[TrialSpec], workers: int, label: str) -> dict[str, dict]:
    """Run ``todo`` on ``workers`` local worker processes, printing each trial as it ends: per
    key (in ``todo``'s order) success, failure reason, status, wall time (s) and the result."""
    pool = LocalPool(workers)
    rows = {}
    try:
        for row in pool.rows(todo, label, TIME_LIMIT_S, DEFAULT_RUNNER):
            result = row.result if isinstance(row.result, dict) else None
            rows[row.key] = {"success": bool(row.success), "failure_reason": row.failure_reason,
                             "status": row.status, "wall_s": round(row.wall_time_s, 2),
                             "result": result}
            print(f"  {row.key:<44} {row.status:<8} {str(row.failure_reason):<22} "
                  f"{row.wall_time_s:7.1f} s", flush=True)
    finally:
        pool.close()
    return {spec.key: rows[spec.key] for spec in todo}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--per-object", type=int, default=5)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--ideal", action="store_true",
                        help="the noise-free sensor (default: the scenario's realistic noise)")
    parser.add_argument("--out", type=Path, help="write the poses and every trial's row here")
    parser.add_argument("--table", type=Path, metavar="FILE.json",
                        help="print the table of an --out file again, running nothing")
    args = parser.parse_args()
    if args.per_object < 1 or args.workers < 1:
        parser.error("--per-object and --workers must be at least 1")
    if args.table:
        print(table(json.loads(args.table.read_text())["rows"]))
        return 0
    poses = draw_poses(args.seed, args.per_object)
    todo = specs(poses, args.ideal)
    print(f"{len(poses)} poses (seed {args.seed}), {len(todo)} trials, {args.workers} workers, "
          f"{os.cpu_count()} cores", flush=True)
    start = time.perf_counter()
    rows = run_all(todo, args.workers, "random-poses")
    wall = time.perf_counter() - start
    ordered = rows
    print()
    print(table(ordered))
    print(f"\n{len(todo)} trials in {wall:.0f} s wall")
    if args.out:
        write_atomically({args.out: (json.dumps({"seed": args.seed, "poses": poses,
                                                 "rows": ordered}, indent=1) + "\n").encode()})
    return 0


if __name__ == "__main__":
    sys.exit(main())
