"""Wall time of the Q-distance: the expanding-polytope method against full Qhull facet enumeration.

Run by hand: ``python benchmarks/bench_quality.py``. For 4 and 5 fingertip contacts with 8 cone
edges (random force-closure grasps on the Φ72 sphere, fixed seed) prints the median and largest time
of :func:`~adagrasp_drake.grasp.quality.q_distance`, of
:func:`~adagrasp_drake.grasp.quality.q_distance_reference` and of the bare
``scipy.spatial.ConvexHull`` call inside it, and the largest disagreement.
"""

import time

import numpy as np
from scipy.spatial import ConvexHull

from adagrasp_drake.grasp.quality import primitive_wrenches, q_distance, q_distance_reference

RADIUS = 0.036
"""The Φ72 sphere (m); the torque scale is 1/RADIUS."""

MU = 0.5
N_EDGES = 8
CASES = 300
SEED = 72


def force_closure_grasps(
    contacts: int, cases: int, rng: np.random.Generator
) -> list[tuple[np.ndarray, ...]]:
    """``cases`` random force-closure grasps (points, inward normals) of ``contacts`` each."""
    grasps = []
    while len(grasps) < cases:
        directions = rng.normal(size=(contacts, 3))
        directions /= np.linalg.norm(directions, axis=1, keepdims=True)
        points, normals = RADIUS * directions, -directions
        d = q_distance(
            points, normals, MU, center=np.zeros(3), torque_scale=1 / RADIUS, n_edges=N_EDGES
        )
        if d < 0:
            grasps.append((points, normals))
    return grasps


def wall_times(function, grasps) -> tuple[np.ndarray, list[float]]:
    """Seconds per call of ``function(points, normals)`` for each grasp, and its results."""
    times, results = [], []
    for points, normals in grasps:
        start = time.perf_counter()
        results.append(function(points, normals))
        times.append(time.perf_counter() - start)
    return np.array(times), results


def quality_rows() -> list[str]:
    """One table row per contact count: median / max ms of the fast, the reference, Qhull alone."""
    rng = np.random.default_rng(SEED)
    arguments = dict(center=np.zeros(3), torque_scale=1 / RADIUS, n_edges=N_EDGES)

    def fast(points, normals):
        return q_distance(points, normals, MU, **arguments)

    def reference(points, normals):
        return q_distance_reference(points, normals, MU, **arguments)

    def hull(points, normals):
        return len(ConvexHull(primitive_wrenches(points, normals, MU, **arguments)).equations)

    rows = []
    for contacts in (4, 5):
        grasps = force_closure_grasps(contacts, CASES, rng)
        fast_times, fast_values = wall_times(fast, grasps)
        reference_times, reference_values = wall_times(reference, grasps)
        hull_times, facets = wall_times(hull, grasps)
        worst = float(np.max(np.abs(np.array(fast_values) - np.array(reference_values))))
        rows.append(
            f"{contacts:>8} x {N_EDGES:<5} {len(grasps):>5} "
            f"{np.median(fast_times) * 1e3:>9.3f} {fast_times.max() * 1e3:>8.2f} "
            f"{np.median(reference_times) * 1e3:>9.3f} {reference_times.max() * 1e3:>8.2f} "
            f"{np.median(hull_times) * 1e3:>9.3f} {int(np.median(facets)):>7} {worst:>10.1e}"
        )
    return rows


def map_rows() -> list[str]:
    """Timing rows of the grasp-quality map (5 mm squares, reg_fc count, mean dQ).

    Per object: the grasp is planned once (not timed), then its direct and its compensated
    17 x 17 map (±40 mm, Δθ = 0) are computed 5 times; the rows give the median and the smallest
    wall time of each map and of the pair, and each map's reg_fc count and mean dQ. The goal is the
    Φ72 sphere's pair within 1 s on one core.
    """
    from adagrasp_drake import objects
    from adagrasp_drake.grasp.maps import quality_map
    from adagrasp_drake.grasp.planning import planned_grasp

    repeats = 5
    rows = [f"{'object':<20} {'direct s':>9} {'comp s':>8} {'both med':>9} {'both min':>9} "
            f"{'fc dir':>6} {'fc comp':>7} {'mean dQ dir':>11} {'mean dQ comp':>12}"]
    for name in ("sphere_d72", "cylinder_d40_h200", "cuboid_40x60x200"):
        obj, plan = objects.get(name), planned_grasp(name)
        direct_times, compensated_times = [], []
        for _ in range(repeats):
            start = time.perf_counter()
            direct = quality_map(obj, plan)
            middle = time.perf_counter()
            compensated = quality_map(obj, plan, compensated=True)
            direct_times.append(middle - start)
            compensated_times.append(time.perf_counter() - middle)
        both = np.add(direct_times, compensated_times)
        rows.append(
            f"{name:<20} {np.median(direct_times):>9.3f} {np.median(compensated_times):>8.3f} "
            f"{np.median(both):>9.3f} {both.min():>9.3f} {direct.reg_fc:>6} "
            f"{compensated.reg_fc:>7} {direct.mean_dq:>11.4f} {compensated.mean_dq:>12.4f}"
        )
    return rows


def main() -> None:
    print("Q-distance wall time, ms (ball Q, random force-closure grasps on the Φ72 sphere, "
          "mu = 0.5)")
    print(
        f"{'contacts x edges':<16} {'cases':>5} {'fast med':>9} {'fast max':>8} {'ref med':>9} "
        f"{'ref max':>8} {'Qhull med':>9} {'facets':>7} {'max |diff|':>10}"
    )
    for row in quality_rows():
        print(row)
    rows = map_rows()
    if rows:
        print()
        print("Grasp-quality map")
        for row in rows:
            print(row)


if __name__ == "__main__":
    main()
