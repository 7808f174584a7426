"""Wall time and real-time factor of 2 s simulated of the scene holding still.

Run by hand: ``python benchmarks/bench_plant.py`` (add ``--objects NAME ...`` for others). The
robot holds the open hand over the object (arm and finger position loops, gravity feed-forward,
hydroelastic contact between object and table); no visualization.
"""

import argparse
import time

from pydrake.systems.analysis import Simulator

from adagrasp_drake.sim.scene import SceneConfig, plant_config
from adagrasp_drake.sim.show import build_holding_scene

SIMULATED_S = 2.0


def measure(name: str, time_step: float) -> tuple[float, float]:
    """Build time and simulation wall time (s) for one object and time step."""
    start = time.perf_counter()
    held = build_holding_scene(SceneConfig(object=name, plant=plant_config(time_step)))
    simulator = Simulator(held.diagram)
    simulator.Initialize()
    built = time.perf_counter()
    simulator.AdvanceTo(SIMULATED_S)
    return built - start, time.perf_counter() - built


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", nargs="+", default=["sphere_d72", "cuboid_40x60x200"])
    args = parser.parse_args()
    print(f"{'object':<20} {'time step':>10} {'build s':>8} {'wall s':>8} {'real-time factor':>17}")
    for name in args.objects:
        for time_step in (0.001, 0.002):
            build, wall = measure(name, time_step)
            print(f"{name:<20} {time_step * 1000:>8.0f} ms {build:>8.2f} {wall:>8.2f} "
                  f"{SIMULATED_S / wall:>17.2f}")


if __name__ == "__main__":
    main()
