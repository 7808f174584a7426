"""Memory of a long-lived trial process: its resident set after each of N trials in one process.

Run by hand from the checkout: ``python benchmarks/bench_memory.py [--trials 50] [--until S]``.
It feeds the trials of ``benchmarks/workload.json`` in turn (round and round if N is larger)
to one :class:`~adagrasp_drake.campaign.execution.TrialProcess` that never retires, and prints
after each trial the process's resident set (VmRSS) and its peak (VmHWM) from ``/proc``, then
the growth from the second trial to the last (the first one loads what every trial shares).
``--until S`` simulates only the first S seconds of each trial (a prefix, judged unfinished),
for a quick look; without it every trial runs whole.
"""

import argparse
import json
import os
import sys
from pathlib import Path

from adagrasp_drake.campaign.execution import TrialProcess
from adagrasp_drake.campaign.plan import TrialSpec
from adagrasp_drake.sim.scenario import scenario_from_data

HERE = Path(__file__).resolve().parent
UNTIL = "ADAGRASP_BENCH_UNTIL_S"


def prefix_or_whole(scenario: dict) -> dict:
    """The trial's JSON result; only its first ``$ADAGRASP_BENCH_UNTIL_S`` seconds if set."""
    from adagrasp_drake.sim.trial import simulate_trial

    until = os.environ.get(UNTIL)
    finished = simulate_trial(scenario_from_data(scenario),
                              until=float(until) if until else None)
    return finished.result.to_json()


def _memory_mib(pid: int) -> tuple[float, float]:
    """(VmRSS, VmHWM) of ``pid`` in MiB."""
    fields = dict(line.split(":", 1) for line in
                  Path(f"/proc/{pid}/status").read_text().splitlines() if ":" in line)
    return tuple(int(fields[k].split()[0]) / 1024.0 for k in ("VmRSS", "VmHWM"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=50)
    parser.add_argument("--until", type=float, default=None)
    args = parser.parse_args()
    os.environ["PYTHONPATH"] = os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")])
    if args.until:
        os.environ[UNTIL] = repr(args.until)
    trials = json.loads((HERE / "workload.json").read_text())
    process = TrialProcess(max_trials=args.trials)
    print(f"{'trial':>5} {'key':<48} {'status':<8} {'RSS MiB':>8} {'peak MiB':>8}")
    rss = []
    try:
        for i in range(args.trials):
            t = trials[i % len(trials)]
            spec = TrialSpec(t["key"], t["object"], t["error_range"], t["index"], t["strategy"],
                             scenario_from_data(t["scenario"]))
            row = process.execute(spec, "memory", 900.0, "bench_memory:prefix_or_whole")
            if process.pid is None:
                raise SystemExit(f"trial {t['key']} ended its process: {row.error}")
            now, peak = _memory_mib(process.pid)
            rss.append(now)
            print(f"{i + 1:>5} {t['key']:<48} {row.status:<8} {now:>8.0f} {peak:>8.0f}",
                  flush=True)
    finally:
        process.close()
    if len(rss) > 2:
        print(f"resident set after trial 2: {rss[1]:.0f} MiB, after trial {len(rss)}: "
              f"{rss[-1]:.0f} MiB ({rss[-1] - rss[1]:+.0f} MiB); peak {max(rss):.0f} MiB")


if __name__ == "__main__":
    sys.exit(main())
