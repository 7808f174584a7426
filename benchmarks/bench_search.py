"""How far the search pose brings the believed pose towards the truth when the estimator refuses
the contacts, with and without the misses (issue 18, item 1), kinematically.

Run by hand: ``python benchmarks/bench_search.py [--seed 0] [--cases 20] [--noise-mm 1.0]``.
Per object, pose errors are drawn (shift uniform in 5-20 mm in a uniform direction, turns
uniform within ±20° for non-rotating bodies) until ``--cases`` of them give a pre-grasp whose
contacts the estimator refuses (at most 400 draws); each pre-grasp is observed along the planned
approach lines (:func:`adagrasp_drake.sensing.search.observe_lines`: fingertip spheres, the
controller's 30 mm overtravel, contact points with Gaussian noise of ``--noise-mm`` per axis).
The table gives the shift still to go (true minus believed, mm) before the search and after it,
from the contacts alone and from the contacts and the swept paths, and the share of cases the
search brought closer. The figures depend on the seed only; the seconds per search do not.
"""

import argparse
import math
import sys
import time

import numpy as np
from pydrake.math import RigidTransform

from adagrasp_drake import objects
from adagrasp_drake.robot.approach import FingerApproach
from adagrasp_drake.grasp.kinematic_grasp import GraspSimulator
from adagrasp_drake.grasp.planning import planned_grasp
from adagrasp_drake.objects.pose import PoseError
from adagrasp_drake.robot import hand
from adagrasp_drake.sensing.estimation import estimate_pose_error
from adagrasp_drake.sensing.search import observe_lines, search_pose

OBJECTS = ("sphere_d50", "sphere_d72", "cylinder_d40_h200", "cylinder_d50_h120",
           "cuboid_50x50x100", "frustum_d40_d70_h90", "cuboid_40x40x160", "prism_s45_h180",
           "block_31x62x100")
MAX_DRAWS = 400


def run(name: str, rng: np.random.Generator, cases: int, noise: float) -> dict:
    obj, plan = objects.get(name), planned_grasp(name)
    overtravel = FingerApproach().overtravel
    lines = GraspSimulator(obj, plan, overtravel=overtravel).lines
    before, alone, with_paths, seconds, draws = [], [], [], [], 0
    while len(before) < cases and draws < MAX_DRAWS:
        draws += 1
        length, angle = rng.uniform(0.005, 0.020), rng.uniform(0.0, 2 * math.pi)
        turn = 0.0 if obj.rotating else math.radians(rng.uniform(-20.0, 20.0))
        true = PoseError(length * math.cos(angle), length * math.sin(angle), turn)
        points, paths = observe_lines(obj, lines, plan.finger_names, true, overtravel,
                                      hand.FINGERTIP_RADIUS)
        points = points + rng.normal(0.0, noise, points.shape)
        if not len(points):
            continue
        estimate = estimate_pose_error(obj, RigidTransform(), points,
                                       components="all" if obj.rotating else "angle")
        if estimate.valid:
            continue
        start = time.perf_counter()
        found = search_pose(obj, points, paths, turn=True)
        seconds.append(time.perf_counter() - start)
        blind = search_pose(obj, points, (), turn=True)
        before.append(true.shift)
        alone.append(math.hypot(blind.error.dx - true.dx, blind.error.dy - true.dy))
        with_paths.append(math.hypot(found.error.dx - true.dx, found.error.dy - true.dy))
    return {"draws": draws, "before": before, "alone": alone, "paths": with_paths,
            "seconds": seconds}


def _mean_max(values) -> str:
    return f"{1000 * np.mean(values):.1f} ({1000 * np.max(values):.1f})" if values else "-"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--cases", type=int, default=20)
    parser.add_argument("--noise-mm", type=float, default=1.0)
    args = parser.parse_args()
    if args.cases < 1 or not (0.0 <= args.noise_mm <= 10.0):
        parser.error("--cases must be at least 1 and --noise-mm within [0, 10]")
    rng = np.random.default_rng(args.seed)
    print(f"seed {args.seed}, {args.cases} refused cases per object (at most {MAX_DRAWS} draws), "
          f"contact noise {args.noise_mm:g} mm")
    print(f"{'object':<22}{'refused':>12}{'to go before':>16}{'contacts only':>16}"
          f"{'with misses':>16}{'closer':>10}{'s/search':>10}")
    for name in OBJECTS:
        r = run(name, rng, args.cases, args.noise_mm / 1000.0)
        n = len(r["before"])
        closer = sum(a < b for a, b in zip(r["paths"], r["before"]))
        refused = f"{n}/{r['draws']}"
        share = f"{closer}/{n}" if n else "-"
        seconds = f"{np.mean(r['seconds']):.2f}" if n else "-"
        print(f"{name:<22}{refused:>12}{_mean_max(r['before']):>16}"
              f"{_mean_max(r['alone']):>16}{_mean_max(r['paths']):>16}{share:>10}{seconds:>10}",
              flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
