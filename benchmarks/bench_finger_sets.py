"""Would three or four fingers grasp more robustly than the planned ones? A test of the paper's
finger sets on our hand.

Run by hand: ``python benchmarks/bench_finger_sets.py [--objects NAME ...] [--samples N]`` (the
15 objects of ``diagrams/campaign_paper.yaml`` by default).

The paper grasps most objects with three or four fingers, the thumb opposing the others; our
planner (:func:`adagrasp_drake.grasp.planning.plan_grasp`) uses every finger that reaches a face.
For each object this keeps the shipped plan's palm pose and contacts and rates, besides the plan
itself, every subset of its fingers made of the thumb and two or three others that is force
closure at zero error and holds the object within the fingertip limit (forces recomputed by
:func:`adagrasp_drake.grasp.forces.grasp_forces`). The score is the robust quality of
:func:`adagrasp_drake.grasp.robust.robust_quality`: the probability of direct force closure (the
kinematic grasp that follows the controller, no compensation) under a uniform error of +-10 mm in
x and y, on the same samples for every finger set, with its Wilson 95 % interval.

The table gives, per object, the plan's fingers and score, and the best subset of three or four
fingers and its score; the last lines count the objects where that subset scores higher than the
plan with disjoint intervals, where it scores lower with disjoint intervals, and where the two
cannot be told apart on these samples.
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from dataclasses import replace
from pathlib import Path

import yaml

from adagrasp_drake import objects
from adagrasp_drake.grasp.forces import GraspForceError, grasp_forces
from adagrasp_drake.grasp.planning import GraspPlan, grasp_quality, planned_grasp
from adagrasp_drake.grasp.robust import ErrorDistribution, robust_quality

PAPER = Path(__file__).resolve().parents[1] / "diagrams" / "campaign_paper.yaml"
SHIFT_MM = 10.0
"""Half-width of the uniform shift the finger sets are rated on, mm (the issue's +-10 mm)."""


def finger_subset(obj, plan: GraspPlan, names: tuple[str, ...]) -> GraspPlan | None:
    """``plan`` with only the fingers ``names`` (same palm and contacts), its dQ and grasp
    forces computed again; None unless it is force closure and holds ``obj`` within the limit."""
    fingers = [f for f in plan.fingers if f.finger in names]
    dq = grasp_quality(obj, [f.E for f in fingers], [f.d for f in fingers])
    if not dq < 0.0:
        return None
    try:
        forces = grasp_forces([f.E for f in fingers], [f.d for f in fingers],
                              obj.friction_fingertip, mass=obj.mass, center=obj.p_OCm)
    except GraspForceError:
        return None
    fingers = tuple(replace(f, force=float(force))
                    for f, force in zip(fingers, forces.normal_forces))
    return GraspPlan(plan.object_name, plan.approach, plan.X_OP, fingers, dq)


def subsets(plan: GraspPlan) -> list[tuple[str, ...]]:
    """The thumb with two or three of the plan's other fingers, in the hand's finger order."""
    thumb, others = plan.finger_names[0], plan.finger_names[1:]
    return [(thumb,) + rest for k in (2, 3) for rest in itertools.combinations(others, k)
            if len(rest) < len(others)]


def rate(obj, plan: GraspPlan, samples: int) -> tuple[float, tuple[float, float]]:
    distribution = ErrorDistribution("uniform", SHIFT_MM, 0.0)
    direct = robust_quality(obj, distribution, samples=samples, seed=0, plan=plan).direct
    return direct.p_fc, direct.p_fc_interval


def _short(names) -> str:
    return "+".join(name[0].upper() for name in names)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--objects", nargs="+", help="default: the paper campaign's 15")
    parser.add_argument("--samples", type=int, default=200, help="pose errors per finger set")
    args = parser.parse_args(argv)
    names = args.objects or yaml.safe_load(PAPER.read_text())["objects"]
    print(f"direct force-closure probability under a uniform +-{SHIFT_MM:g} mm shift, "
          f"{args.samples} samples (seed 0), Wilson 95 % interval; fingers T I M R L")
    print(f"{'object':<22} {'plan':<10} {'P_fc':>20}   {'best of 3-4':<10} {'P_fc':>20} "
          f"{'sets':>4} {'s':>6}")
    better = worse = tied = 0
    for name in names:
        start = time.perf_counter()
        obj = objects.get(name)
        plan = planned_grasp(name)
        p_plan, ci_plan = rate(obj, plan, args.samples)
        rated = []
        for subset in subsets(plan):
            candidate = finger_subset(obj, plan, subset)
            if candidate is not None:
                rated.append((rate(obj, candidate, args.samples), subset))
        line = (f"{name:<22} {_short(plan.finger_names):<10} "
                f"{p_plan:6.3f} [{ci_plan[0]:.3f}, {ci_plan[1]:.3f}]   ")
        if rated:
            (p_best, ci_best), subset = max(rated, key=lambda item: item[0][0])
            line += (f"{_short(subset):<10} {p_best:6.3f} [{ci_best[0]:.3f}, {ci_best[1]:.3f}] "
                     f"{len(rated):>4}")
            if ci_best[0] > ci_plan[1]:
                better += 1
            elif ci_best[1] < ci_plan[0]:
                worse += 1
            else:
                tied += 1
        else:
            line += f"{'-':<10} {'-':>20} {0:>4}"
        print(line + f" {time.perf_counter() - start:6.1f}", flush=True)
    print(f"best 3-4 finger subset vs plan: higher {better}, lower {worse}, "
          f"not distinguished {tied} (objects with a valid subset: {better + worse + tied})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
