"""Show the scene of diagrams/show_scene.yaml: simulate 1 s, write a Meshcat replay.

    python examples/show_scene.py [--live] [--html scene.html]

``--live`` serves Meshcat on localhost (the URL is printed) and paces the run at real time.
"""

import argparse
from pathlib import Path

from adagrasp_drake.cli import load_scene_config
from adagrasp_drake.sim.show import show
from adagrasp_drake.sim.visualization import start_meshcat

SCENARIO = Path(__file__).resolve().parent.parent / "diagrams" / "show_scene.yaml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--html", default="scene.html", help="where to write the replay")
    parser.add_argument("--live", action="store_true", help="also pace the run for a browser")
    args = parser.parse_args()
    config = load_scene_config(SCENARIO)
    meshcat = start_meshcat()
    if args.live:
        print(f"open {meshcat.web_url()}")
    result = show(config, duration=1.0, meshcat=meshcat, html=args.html,
                  realtime_rate=1.0 if args.live else 0.0)
    print(f"object moved {result.object_drift_m * 1000:.3f} mm; replay written to {result.replay}")


if __name__ == "__main__":
    main()
