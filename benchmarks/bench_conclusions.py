"""Do the paper's three conclusions on its quality maps hold in ours? One table, three verdicts.

Run by hand: ``python benchmarks/bench_conclusions.py [--objects NAME ...]`` (the 15 objects of
``diagrams/campaign_paper.yaml`` by default; about 5 s an object on one core).

For each object it derives the compensation rule afresh
(:func:`adagrasp_drake.grasp.thresholds.derive_compensation`, the maps of
``diagrams/compensation.yaml``) and prints eps1, eps2, the direct and compensated reg_fc counts
(of the 289 squares within +-40 mm), theta_eps for the non-rotating bodies, and the principal
axis of the direct map's reg_fc squares against the hand's pinch direction. Then it checks the
paper's conclusions, each by a stated test on those figures:

1. "the position error has a great influence on the rotating body, the angle error on the
   non-rotating body; the position error affects the non-rotating body less": the mean direct
   reg_fc of the rotating bodies is below that of the non-rotating ones, and every non-rotating
   body loses force closure at a turn of at most 30 deg (theta_eps < 30).
2. "the principal axis of the grasp region is perpendicular to the pinching direction of the
   thumb and the other fingers": for most objects the reg_fc squares' principal axis (the larger
   eigenvector of their (dx, dy) covariance) lies within 30 deg of the perpendicular of the pinch
   direction (the thumb's horizontal push direction against the mean of the others'), when the
   region is elongated (eigenvalue ratio >= 1.5); rounder regions are counted apart.
3. "in a small error range the grasp quality has no significant change": eps1 > 0 for most
   objects (the grasp as planned survives the first ring of shifts).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
import yaml

from adagrasp_drake import objects
from adagrasp_drake.grasp.maps import RANGE, STEP, grasp_simulator, simulated_map
from adagrasp_drake.grasp.thresholds import derive_compensation

PAPER = Path(__file__).resolve().parents[1] / "diagrams" / "campaign_paper.yaml"
ELONGATED = 1.5
"""Eigenvalue ratio above which a reg_fc region has a principal axis worth comparing."""
AXIS_TOLERANCE_DEG = 30.0


def pinch_direction(plan) -> np.ndarray:
    """The unit horizontal direction from the thumb's push to the other fingers' mean push."""
    d = np.array([f.d[:2] for f in plan.fingers])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    pinch = d[1:].mean(axis=0) - d[0]
    return pinch / np.linalg.norm(pinch)


def principal_axis(dx: np.ndarray, dy: np.ndarray) -> tuple[np.ndarray, float]:
    """The larger principal axis of the points (dx, dy) and the ratio of the eigenvalues."""
    values, vectors = np.linalg.eigh(np.cov(np.vstack([dx, dy])))
    return vectors[:, 1], float(values[1] / max(values[0], 1e-12))


def row_of(name: str) -> dict:
    obj = objects.get(name)
    rule = derive_compensation(obj)
    simulator = grasp_simulator(obj, None)
    direct = simulated_map(simulator, RANGE, STEP, 0.0, "direct")
    fc = direct.fc_mask
    axis, ratio = principal_axis(direct.dx[fc], direct.dy[fc]) if fc.sum() >= 3 else (None, 1.0)
    pinch = pinch_direction(simulator.plan)
    angle = (math.degrees(math.acos(min(1.0, abs(float(axis @ pinch)))))
             if axis is not None else math.nan)
    return {"object": name, "rotating": obj.rotating, "eps1": rule.eps1_mm, "eps2": rule.eps2_mm,
            "direct": rule.direct_reg_fc, "compensated": rule.compensated_reg_fc,
            "theta": rule.theta_eps_deg, "axis_to_pinch_deg": angle, "ratio": ratio,
            "fingers": "-".join(f[:2] for f in simulator.plan.finger_names)}


def verdicts(rows: list[dict]) -> list[str]:
    rot = [r["direct"] for r in rows if r["rotating"]]
    non = [r["direct"] for r in rows if not r["rotating"]]
    thetas = [r["theta"] for r in rows if not r["rotating"]]
    one = bool(rot and non and np.mean(rot) < np.mean(non) and max(thetas) < 30.0)
    elongated = [r for r in rows if r["ratio"] >= ELONGATED]
    perpendicular = [r for r in elongated if r["axis_to_pinch_deg"] >= 90.0 - AXIS_TOLERANCE_DEG]
    two = len(perpendicular) > len(elongated) / 2
    positive = [r for r in rows if r["eps1"] > 0.0]
    three = len(positive) > len(rows) / 2
    return [
        f"(1) {'holds' if one else 'does not hold'}: mean direct reg_fc rotating "
        f"{np.mean(rot):.1f} vs non-rotating {np.mean(non):.1f} squares; theta_eps of the "
        f"non-rotating bodies {', '.join(f'{t:g}' for t in thetas)} deg",
        f"(2) {'holds' if two else 'does not hold'}: {len(perpendicular)} of {len(elongated)} "
        f"elongated reg_fc regions (eigenvalue ratio >= {ELONGATED:g}) have their principal axis "
        f"within {AXIS_TOLERANCE_DEG:g} deg of the pinch direction's perpendicular "
        f"({len(rows) - len(elongated)} regions are rounder)",
        f"(3) {'holds' if three else 'does not hold'}: eps1 > 0 for {len(positive)} of "
        f"{len(rows)} objects (eps1 = 5 mm for {sum(r['eps1'] == 5.0 for r in rows)}, "
        f">= 10 mm for {sum(r['eps1'] >= 10.0 for r in rows)})",
    ]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", nargs="+", help="objects (default: the paper campaign's 15)")
    args = parser.parse_args()
    names = args.objects or yaml.safe_load(PAPER.read_text())["objects"]
    start = time.perf_counter()
    rows = []
    print(f"{'object':<22}{'fingers':<16}{'eps1':>6}{'eps2':>6}{'direct':>8}{'comp.':>7}"
          f"{'theta':>7}{'axis/pinch':>12}{'ratio':>7}")
    for name in names:
        row = row_of(name)
        rows.append(row)
        theta = "-" if row["theta"] is None else f"{row['theta']:g}"
        print(f"{name:<22}{row['fingers']:<16}{row['eps1']:>6g}{row['eps2']:>6g}"
              f"{row['direct']:>8}{row['compensated']:>7}{theta:>7}"
              f"{row['axis_to_pinch_deg']:>11.0f}°{row['ratio']:>7.1f}", flush=True)
    print()
    for line in verdicts(rows):
        print(line)
    print(f"\n{len(rows)} objects in {time.perf_counter() - start:.0f} s (mm, squares of 289, deg)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
