"""How far a resting, turned Φ72 sphere creeps on its mesh facets, per discrete solver.

Run by hand: ``python benchmarks/bench_rest.py``. Prints the horizontal drift (mm) between 0.3 s
and 2.3 s of simulated time for a few sphere orientations; the reason the scenes default to ``sap``.
"""

from adagrasp_drake.sim.rest import rest_drift
from adagrasp_drake.sim.scene import CONTACT_APPROXIMATIONS, SceneConfig

ORIENTATIONS = ((0.0, 0.0, 0.0), (0.3, 0.7, 0.2), (1.1, 0.2, 2.0))
"""Roll, pitch, yaw of the sphere, rad."""


def main() -> None:
    print(f"{'solver':<8} " + " ".join(f"{'rpy ' + str(rpy):>22}" for rpy in ORIENTATIONS))
    for approximation in CONTACT_APPROXIMATIONS:
        config = SceneConfig(object="sphere_d72")
        config.plant.discrete_contact_approximation = approximation
        drifts = [rest_drift(config, rpy=rpy, duration_s=2.0).horizontal for rpy in ORIENTATIONS]
        print(f"{approximation:<8} " + " ".join(f"{d * 1000:>19.3f} mm" for d in drifts))


if __name__ == "__main__":
    main()
