"""Sensor noise against estimation error and success: the sphere and block experiments.

Run by hand: ``python benchmarks/bench_noise.py [--seeds 3] [--workers 2]``. Each experiment
(``diagrams/grasp_sphere_finger.yaml``, ``diagrams/grasp_block.yaml``, adaptive) runs at each
tactile location noise sigma (0 to 4 mm, encoders and forces exact) and at each joint-encoder noise
sigma (tactile exact), ``--seeds`` seeds per level, in parallel trial processes (the campaign's
local pool). It prints per level the success rate and the estimation error (each component's first
estimate against the truth, as in ``adagrasp report``: position mm, angle deg, mean and max), then,
per experiment, the first level whose mean estimation error reaches the paper's hardware figures
(about 3 mm and 4 deg) with its success rate, and the first level whose success rate falls below the
noise-free one.
"""

import argparse
from dataclasses import replace

from adagrasp_drake.campaign.plan import TrialSpec
from adagrasp_drake.campaign.execution import LocalPool
from adagrasp_drake.paths import diagrams_dir
from adagrasp_drake.campaign.report import summarize
from adagrasp_drake.sim.scenario import load_scenario
from adagrasp_drake.campaign.worker import DEFAULT_RUNNER

EXPERIMENTS = ("sphere_finger", "block")
LOCATION_SIGMAS_MM = (0.0, 1.0, 2.0, 3.0, 4.0)
ENCODER_SIGMAS_RAD = (0.001, 0.002, 0.005, 0.01)
PAPER_POSITION_MM, PAPER_ANGLE_DEG = 3.0, 4.0


def levels():
    """(label, location sigma mm, encoder sigma rad) in the order printed."""
    out = [(f"tactile {s:g} mm", s, 0.0) for s in LOCATION_SIGMAS_MM]
    return out + [(f"encoder {s:g} rad", 0.0, s) for s in ENCODER_SIGMAS_RAD]


def specs(seeds: int) -> list[TrialSpec]:
    out = []
    for name in EXPERIMENTS:
        base = load_scenario(diagrams_dir() / f"grasp_{name}.yaml")
        for label, location, encoder in levels():
            for seed in range(seeds):
                tactile = replace(base.tactile, location_sigma_mm=location,
                                  encoder_sigma_rad=encoder, force_sigma_n=0.0)
                scenario = replace(base, strategy="adaptive", seed=seed, tactile=tactile)
                out.append(TrialSpec(f"{name}/{label}/{seed}", scenario.object, label, seed,
                                     "adaptive", scenario.validate()))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3, help="seeds per noise level")
    parser.add_argument("--workers", type=int, default=2, help="trials at once")
    args = parser.parse_args()
    todo = specs(args.seeds)
    rows = list(LocalPool(args.workers).rows(todo, "bench_noise", 900.0, DEFAULT_RUNNER))
    print(f"{'experiment':<14} {'noise':<18} {'success':>8} {'pos mean':>8} {'pos max':>8} "
          f"{'ang mean':>8} {'ang max':>8}   (mm, deg)")
    for name in EXPERIMENTS:
        found = dropped = None
        baseline = None
        for label, _, _ in levels():
            group = [r for r in rows if r.key.startswith(f"{name}/{label}/")]
            summary = summarize(group)
            cell = summary.total()
            stats = next(iter(summary.estimation.values()), None)
            pos = stats.position_mm if stats else []
            ang = stats.angle_deg if stats else []
            pos_mean = sum(pos) / len(pos) if pos else float("nan")
            ang_mean = sum(ang) / len(ang) if ang else float("nan")
            print(f"{name:<14} {label:<18} {cell.successes:>3}/{cell.trials:<4} "
                  f"{pos_mean:>8.2f} {max(pos, default=float('nan')):>8.2f} "
                  f"{ang_mean:>8.2f} {max(ang, default=float('nan')):>8.2f}")
            baseline = cell.rate if baseline is None else baseline
            if found is None and (pos_mean >= PAPER_POSITION_MM or ang_mean >= PAPER_ANGLE_DEG):
                found = (label, cell)
            if dropped is None and cell.rate < baseline:
                dropped = (label, cell)
        paper = ("not reached" if found is None else
                 f"{found[0]}, success {found[1].successes}/{found[1].trials}")
        drop = ("no drop" if dropped is None else
                f"{dropped[0]} ({dropped[1].successes}/{dropped[1].trials})")
        print(f"  {name}: estimation error of ~{PAPER_POSITION_MM:g} mm / "
              f"{PAPER_ANGLE_DEG:g} deg first at {paper}; success first drops at {drop}")


if __name__ == "__main__":
    main()
