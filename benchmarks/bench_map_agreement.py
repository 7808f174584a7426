"""Do the quality maps agree with the dynamics? Kinematic squares against force-coordination trials.

Run by hand: ``python benchmarks/bench_map_agreement.py [--workers 2] [--out FILE.json]
[--sample FILE.json]``; ``--table FILE.json`` prints a run's tables again, ``--freeze [--seed N]``
draws a sample (seed 0 by default) into the ``--sample`` file. Two samples are committed:
``map_agreement.json`` (seed 0), which the kinematic model was developed against, and
``map_agreement_holdout.json`` (seed 1), drawn after the model was fixed, to test it on offsets
it never saw.

Each sample holds, for six of the paper's objects (two spheres,
two cylinders, a cuboid, a frustum), four shifts in each of three rings of the shift length (near
0-8 mm, medium 8-16 mm, far 16-24 mm; the direction uniform around the circle, no turn, as the
maps at 0°): 72 offsets, each with a trial seed. Each offset is judged twice: by the kinematic
grasp of the direct quality map (:func:`adagrasp_drake.grasp.maps.grasp_simulator`: region
``fc``, ``grasp`` or ``out``) and by a force-coordination trial in the simulator (the noise-free
sensor, as the maps know no noise), whose success is the trial judge's. The tables: the
confusion matrix (map region against trial outcome) overall and per ring and object, and the
two hit rates, the share of the trials that succeed which the map calls ``fc`` and the share of
those that fail which it calls ``grasp`` or ``out`` (issue 19's target: both at least 75 %).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
from bench_random_poses import run_all

from adagrasp_drake import objects
from adagrasp_drake.campaign.plan import TrialSpec
from adagrasp_drake.files import write_atomically
from adagrasp_drake.grasp.kinematic_grasp import REGIONS
from adagrasp_drake.grasp.maps import grasp_simulator
from adagrasp_drake.objects.pose import PoseError
from adagrasp_drake.sim.scenario import Scenario
from adagrasp_drake.sim.scene import PoseErrorConfig

SAMPLE = Path(__file__).with_name("map_agreement.json")
HOLDOUT = Path(__file__).with_name("map_agreement_holdout.json")
OBJECTS = ("sphere_d50", "sphere_d72", "cylinder_d40_h200", "cylinder_d50_h120",
           "cuboid_50x50x100", "frustum_d40_d70_h90")
RINGS_MM = {"near": (0.0, 8.0), "medium": (8.0, 16.0), "far": (16.0, 24.0)}
PER_RING = 4


def draw_sample(seed: int = 0) -> list[dict]:
    """The stratified offsets: per object and ring, :data:`PER_RING` shifts (mm) and seeds."""
    rng = np.random.default_rng(seed)
    sample = []
    for name in OBJECTS:
        for ring, (low, high) in RINGS_MM.items():
            for index in range(PER_RING):
                length = rng.uniform(low, high)
                direction = rng.uniform(0.0, 2.0 * math.pi)
                sample.append({"object": name, "ring": ring, "index": index,
                               "dx_mm": round(length * math.cos(direction), 3),
                               "dy_mm": round(length * math.sin(direction), 3),
                               "seed": int(rng.integers(0, 2**31 - 1))})
    return sample


def key_of(offset: dict) -> str:
    return f"{offset['object']}/{offset['ring']}/{offset['index']}"


def kinematic_regions(sample: list[dict]) -> dict[str, str]:
    """Each offset's region in the direct quality map's kinematic grasp."""
    regions = {}
    for name in OBJECTS:
        simulator = grasp_simulator(objects.get(name), None)
        for offset in (o for o in sample if o["object"] == name):
            error = PoseError(offset["dx_mm"] / 1000.0, offset["dy_mm"] / 1000.0, 0.0)
            regions[key_of(offset)] = simulator.simulate(error).region
    return regions


def specs(sample: list[dict]) -> list[TrialSpec]:
    """A force-coordination trial per offset, with the noise-free sensor."""
    out = []
    for offset in sample:
        scenario = Scenario(object=offset["object"], strategy="force_coordination",
                            seed=offset["seed"],
                            pose_error=PoseErrorConfig(offset["dx_mm"], offset["dy_mm"], 0.0))
        scenario.tactile.ideal = True
        out.append(TrialSpec(key_of(offset), offset["object"], offset["ring"], offset["index"],
                             "force_coordination", scenario.validate()))
    return out


def _matrix(pairs: list[tuple[str, bool, str | None]]) -> list[str]:
    """The confusion matrix of (region, success, failure reason) and the two hit rates."""
    count = Counter((region, success) for region, success, _ in pairs)
    lines = [f"  {'map region':<12}{'trial succeeds':>16}{'trial fails':>14}   failures"]
    for region in reversed(REGIONS):
        reasons = Counter(reason for r, ok, reason in pairs if r == region and not ok)
        lines.append(f"  {region:<12}{count[(region, True)]:>16}{count[(region, False)]:>14}   "
                     + (", ".join(f"{k} {v}" for k, v in sorted(reasons.items())) or "-"))
    wins = sum(1 for _, ok, _ in pairs if ok)
    losses = len(pairs) - wins
    fc_hit = count[("fc", True)]
    fail_hit = losses - count[("fc", False)]
    lines.append(f"  fc hit rate {fc_hit}/{wins}"
                 + (f" ({100 * fc_hit / wins:.0f} %)" if wins else "")
                 + f", failure hit rate {fail_hit}/{losses}"
                 + (f" ({100 * fail_hit / losses:.0f} %)" if losses else ""))
    return lines


def tables(regions: dict[str, str], rows: dict[str, dict]) -> str:
    """The confusion matrices: all offsets, then per ring, then per object."""
    def pairs(keys):
        return [(regions[k], bool(rows[k]["success"]), rows[k]["failure_reason"]) for k in keys]

    keys = list(rows)
    lines = [f"all {len(keys)} offsets"] + _matrix(pairs(keys))
    for ring in RINGS_MM:
        chosen = [k for k in keys if k.split("/")[1] == ring]
        lines += ["", f"{ring} ({RINGS_MM[ring][0]:g}-{RINGS_MM[ring][1]:g} mm), "
                  f"{len(chosen)} offsets"] + _matrix(pairs(chosen))
    for name in OBJECTS:
        chosen = [k for k in keys if k.split("/")[0] == name]
        lines += ["", f"{name}, {len(chosen)} offsets"] + _matrix(pairs(chosen))
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, help="write the regions and every trial's row here")
    parser.add_argument("--table", type=Path, metavar="FILE.json",
                        help="print the tables of an --out file again, running nothing")
    parser.add_argument("--sample", type=Path, default=SAMPLE,
                        help=f"the offsets to judge (default {SAMPLE.name}; {HOLDOUT.name} is the "
                             "held-out one)")
    parser.add_argument("--freeze", action="store_true",
                        help="draw a sample (--seed) into the --sample file and stop")
    parser.add_argument("--seed", type=int, default=0, help="with --freeze: the sample's seed")
    args = parser.parse_args()
    if args.workers < 1:
        parser.error("--workers must be at least 1")
    if args.freeze:
        drawn = draw_sample(args.seed)
        write_atomically({args.sample: (json.dumps(drawn, indent=1) + "\n").encode()})
        print(f"{args.sample}: {len(drawn)} offsets (seed {args.seed})")
        return 0
    if args.table:
        data = json.loads(args.table.read_text())
        print(tables(data["regions"], data["rows"]))
        return 0
    sample = json.loads(args.sample.read_text())
    start = time.perf_counter()
    regions = kinematic_regions(sample)
    print(f"{len(sample)} offsets; kinematic regions in {time.perf_counter() - start:.1f} s: "
          + ", ".join(f"{k} {v}" for k, v in sorted(Counter(regions.values()).items())),
          flush=True)
    todo = specs(sample)
    print(f"{len(todo)} force-coordination trials, {args.workers} workers, "
          f"{os.cpu_count()} cores", flush=True)
    start = time.perf_counter()
    rows = run_all(todo, args.workers, "map-agreement")
    wall = time.perf_counter() - start
    print()
    print(tables(regions, rows))
    print(f"\n{len(todo)} trials in {wall:.0f} s wall")
    if args.out:
        write_atomically({args.out: (json.dumps({"regions": regions, "rows": rows}, indent=1)
                                     + "\n").encode()})
    return 0


if __name__ == "__main__":
    sys.exit(main())
