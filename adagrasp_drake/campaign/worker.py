"""One campaign trial in a process of its own: ``python -m adagrasp_drake.campaign.worker OUT``.

Reads one line of JSON, ``{"runner": "module:function", "scenario": {...}}``, on stdin, calls the
runner on the scenario and writes ``{"result": ...}`` to the file ``OUT``, or ``{"error": "..."}``
if it raised. A process per trial keeps a crash or a hang from taking the campaign with it: the
campaign stops it at its time limit.

Stdin is the trial's lifeline: the parent keeps its end of the pipe open while the trial runs, and
a thread here exits the process at once when it reads end-of-file. The kernel closes that end when
the parent *process* dies, however it dies (even ``kill -9``), so no trial outlives the campaign or
the Dask worker that started it; a parent *thread* ending closes nothing (Linux's
``PR_SET_PDEATHSIG``, used before, fired then: trials are started from pool threads). To run one
by hand, keep its stdin open: ``(cat task.json; sleep infinity) | python -m ... OUT``.
"""

from __future__ import annotations

import importlib
import json
import os
import sys
import threading
from pathlib import Path

DEFAULT_RUNNER = "adagrasp_drake.campaign.worker:run_scenario"

PARENT_GONE = 70
"""The exit code of a trial whose parent's end of stdin closed (nobody is left to read it)."""


def run_scenario(scenario: dict) -> dict:
    """Run the trial of ``scenario`` (the ``plain_data`` of a Scenario); its JSON result."""
    from adagrasp_drake.sim.scenario import scenario_from_data
    from adagrasp_drake.sim.trial import run_trial

    loaded = scenario_from_data(scenario)
    result, _ = run_trial(loaded)
    return result.to_json()


def resolve(runner: str):
    """The function named ``module:function``."""
    module, _, name = runner.partition(":")
    if not module or not name:
        raise ValueError(f"runner must be 'module:function', got {runner!r}")
    return getattr(importlib.import_module(module), name)


def _follow_parent() -> None:
    """Exit this process as soon as stdin reaches end-of-file: the parent process is gone."""
    def watch() -> None:
        while os.read(0, 4096):  # the parent writes nothing more: only end-of-file comes
            pass
        os._exit(PARENT_GONE)

    threading.Thread(target=watch, name="lifeline", daemon=True).start()


def main(argv: list[str] | None = None) -> int:
    out = (argv if argv is not None else sys.argv[1:])[0]
    line = sys.stdin.buffer.readline()
    if not line.endswith(b"\n"):  # the parent died before it had sent the whole task
        os._exit(PARENT_GONE)
    _follow_parent()
    task = json.loads(line)
    try:
        answer = {"result": resolve(task["runner"])(task["scenario"])}
    except Exception as error:  # the trial's failure is the campaign's record, not a crash
        answer = {"error": f"{type(error).__name__}: {' '.join(str(error).split())}"}
    Path(out).write_text(json.dumps(answer))
    return 0


if __name__ == "__main__":
    sys.exit(main())
