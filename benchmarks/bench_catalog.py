"""Every catalog object at its nominal pose under the adaptive strategy (issue 18, item 6: each
object builds and runs, its planned grasp within the arm's reach).

Run by hand: ``python benchmarks/bench_catalog.py [--workers 2] [--out FILE.json]``. One trial
per object, zero pose error, default sensing, seed 0; prints each outcome, then the count. The
outcomes do not depend on the machine; the wall times do.
"""

import argparse
import json
import sys
import time
from collections import Counter
from pathlib import Path

from bench_random_poses import run_all

from adagrasp_drake import objects
from adagrasp_drake.campaign.plan import TrialSpec
from adagrasp_drake.files import write_atomically
from adagrasp_drake.sim.scenario import Scenario


def specs() -> list[TrialSpec]:
    """One adaptive trial per catalog object at zero pose error."""
    return [TrialSpec(f"{name}/adaptive", name, "nominal", 0, "adaptive",
                      Scenario(object=name, strategy="adaptive").validate())
            for name in (obj.name for obj in objects.catalog())]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, help="write every trial's row here (JSON)")
    args = parser.parse_args()
    if args.workers < 1:
        parser.error("--workers must be at least 1")
    start = time.perf_counter()
    rows = run_all(specs(), args.workers, "catalog")
    print(f"{len(rows)} trials in {time.perf_counter() - start:.0f} s wall")
    wins = sum(row["success"] for row in rows.values())
    reasons = Counter(row["failure_reason"] for row in rows.values() if not row["success"])
    print(f"\n{wins}/{len(rows)} objects grasped at the nominal pose; failures: "
          f"{', '.join(f'{k} {v}' for k, v in sorted(reasons.items())) or 'none'}")
    if args.out:
        write_atomically({args.out: (json.dumps({"rows": rows}, indent=1) + "\n").encode()})
    return 0


if __name__ == "__main__":
    sys.exit(main())
