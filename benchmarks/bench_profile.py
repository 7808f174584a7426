"""Where one trial's wall time goes: process start, imports, diagram build, the plant's step,
each system's Python callbacks, the monitor, logging and judging.

Run by hand: ``python benchmarks/bench_profile.py [SCENARIO.yaml] [--strategies adaptive
force_coordination]`` (default: ``diagrams/grasp_sphere_finger.yaml``, both strategies). Each
strategy runs in a fresh interpreter, as a campaign trial does: the child times its imports, runs
the trial once unprofiled (the wall figures: a cold diagram build, the simulation, the judging),
then once more under ``cProfile`` to split the simulation: the Python callbacks Drake calls
(grouped by the module that defines them: a system, the trial's monitor) and what is left, the
C++ side (the plant's discrete step with geometry queries and the contact solver, the loggers,
the framework's event dispatch). The profiled run's shares are applied to the unprofiled
simulation time (cProfile slows Python callbacks, so the Python shares are upper bounds).
"""

import argparse
import cProfile
import json
import pstats
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "diagrams" / "grasp_sphere_finger.yaml"


def _group(filename: str) -> str:
    """The row a Python callback's time is counted in: its module within the package."""
    path = Path(filename)
    if "adagrasp_drake" not in path.parts:
        return "other Python"
    parts = path.parts[path.parts.index("adagrasp_drake") + 1:]
    return "/".join(parts).removesuffix(".py")


def _callbacks(stats: pstats.Stats, simulate: tuple) -> dict[str, float]:
    """Cumulative seconds of the Python functions Drake calls from inside ``simulate`` (the
    stats keys of Simulator.Initialize and AdvanceTo), grouped by module."""
    groups: dict[str, float] = {}
    for func, (_, _, _, _, callers) in stats.stats.items():
        from_drake = sum(callers[c][3] for c in simulate if c in callers)
        if from_drake > 0:
            groups[_group(func[0])] = groups.get(_group(func[0]), 0.0) + from_drake
    return groups


def child(scenario_path: str, strategy: str, started: float) -> dict:
    """The timings of one trial in this (fresh) process, as a dict of seconds."""
    t0 = time.perf_counter()
    from adagrasp_drake.sim import trial
    from adagrasp_drake.sim.diagram import build_grasp_diagram
    from adagrasp_drake.sim.scenario import load_scenario
    imports = time.perf_counter() - t0

    scenario = load_scenario(scenario_path)
    scenario.strategy = strategy
    t = time.perf_counter()
    build_grasp_diagram(scenario)
    build_cold = time.perf_counter() - t
    finished = trial.simulate_trial(scenario)
    simulated = finished.result.sim_time_s
    simulate_wall = finished.result.wall_time_s

    profile = cProfile.Profile()
    profile.enable()
    trial.simulate_trial(scenario)
    profile.disable()
    stats = pstats.Stats(profile)
    simulate = tuple(f for f in stats.stats if f[0] == "~" and f[2].rsplit(".", 1)[-1]
                     in ("Initialize>", "AdvanceTo>"))
    simulate_profiled = sum(stats.stats[f][3] for f in simulate)
    build_warm = sum(v[3] for f, v in stats.stats.items() if f[2] == "build_grasp_diagram")
    judging = sum(v[3] for f, v in stats.stats.items()
                  if f[2] in ("judge", "_collect_log") and f[0].endswith("trial.py"))
    callbacks = _callbacks(stats, simulate)
    scale = simulate_wall / simulate_profiled
    rows = {f"python: {name}": seconds * scale for name, seconds in callbacks.items()}
    rows["C++: plant step, contact, loggers, dispatch"] = (
        simulate_wall - sum(rows.values()))
    return {"strategy": strategy, "success": finished.result.success,
            "simulated_s": simulated, "before_main_s": t0 - started, "imports_s": imports,
            "build_cold_s": build_cold, "build_warm_s": build_warm,
            "simulate_s": simulate_wall, "judge_s": judging, "simulate_rows": rows}


def run_child(scenario: str, strategy: str) -> dict:
    """Run :func:`child` in a fresh interpreter; its timings plus the interpreter's start."""
    start = time.perf_counter()
    out = subprocess.run([sys.executable, __file__, scenario, "--child", strategy,
                          "--started", repr(time.time())], capture_output=True, text=True,
                         cwd=ROOT)
    if out.returncode != 0:
        raise SystemExit(f"the {strategy} trial failed:\n{out.stderr}")
    timings = json.loads(out.stdout.strip().splitlines()[-1])
    timings["process_wall_s"] = time.perf_counter() - start
    return timings


def table(results: list[dict]) -> str:
    """The timings of each strategy side by side, seconds and share of the process's wall."""
    names = ["interpreter start", "imports", "diagram build (cold)", "simulation", "judging"]
    keys = ["before_main_s", "imports_s", "build_cold_s", "simulate_s", "judge_s"]
    sim_rows = sorted({k for r in results for k in r["simulate_rows"]},
                      key=lambda k: -max(r["simulate_rows"].get(k, 0.0) for r in results))
    head = f"{'part':<52}" + "".join(f"{r['strategy']:>26}" for r in results)
    lines = [head, "-" * len(head)]

    def row(label, values, walls):
        cells = "".join(f"{v:>10.2f} s {100 * v / w:>6.1f} %      " for v, w in zip(values, walls))
        lines.append(f"{label:<52}{cells}")

    walls = [r["before_main_s"] + r["imports_s"] + r["build_cold_s"] + r["simulate_s"]
             + r["judge_s"] for r in results]
    for name, key in zip(names, keys):
        row(name, [r[key] for r in results], walls)
        if key == "simulate_s":
            for k in sim_rows:
                row(f"  {k}", [r["simulate_rows"].get(k, 0.0) for r in results], walls)
    row("sum of the parts", walls, walls)
    lines.append(f"{'process wall (parent clock)':<52}" + "".join(
        f"{r['process_wall_s']:>10.2f} s{'':>15}" for r in results))
    lines.append(f"{'simulated time':<52}" + "".join(
        f"{r['simulated_s']:>10.2f} s{'':>15}" for r in results))
    lines.append(f"{'real-time factor of the simulation':<52}" + "".join(
        f"{r['simulated_s'] / r['simulate_s']:>12.2f}{'':>14}" for r in results))
    lines.append(f"{'diagram build (warm, profiled: an upper bound)':<52}" + "".join(
        f"{r['build_warm_s']:>10.2f} s{'':>15}" for r in results))
    lines.append(f"{'success':<52}" + "".join(f"{str(r['success']):>12}{'':>14}"
                                                for r in results))
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default=str(DEFAULT))
    parser.add_argument("--strategies", nargs="+", default=["adaptive", "force_coordination"])
    parser.add_argument("--child", help=argparse.SUPPRESS)
    parser.add_argument("--started", type=float, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        started = time.perf_counter() - (time.time() - args.started)
        print(json.dumps(child(args.scenario, args.child, started)))
        return
    results = [run_child(args.scenario, s) for s in args.strategies]
    print(f"{Path(args.scenario).name}, one fresh interpreter per strategy")
    print(table(results))


if __name__ == "__main__":
    main()
