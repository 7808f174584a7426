"""Campaign trials in processes of their own: ``python -m adagrasp_drake.campaign.worker OUT``
runs one, ``... worker --serve`` one after another.

A task is one line of JSON, ``{"runner": "module:function", "scenario": {...}}``, on stdin; the
runner's result is answered as ``{"result": ...}``, or ``{"error": "..."}`` if it raised: into
the file ``OUT``, or as one line on stdout under ``--serve``. A trial process keeps a crash or a
hang from taking the campaign with it: the campaign stops it at its time limit and, under
``--serve``, starts another for the next trial.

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
import queue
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


def answer(task: dict) -> dict:
    """``{"result": ...}`` of the task's runner on its scenario, or ``{"error": "..."}``."""
    try:
        return {"result": resolve(task["runner"])(task["scenario"])}
    except Exception as error:  # the trial's failure is the campaign's record, not a crash
        return {"error": f"{type(error).__name__}: {' '.join(str(error).split())}"}


def serve() -> int:
    """Run tasks one after another in this process (``--serve``): one line of JSON on stdin
    each, answered by one line of JSON on stdout. Python and Drake are imported once; each trial
    builds its own diagram. End-of-file on stdin ends the process at once, mid-trial too: the
    parent has closed it or is gone."""
    answers = os.fdopen(os.dup(1), "w", encoding="utf-8")
    os.dup2(2, 1)  # what a trial prints goes to stderr, never into the answers
    sys.stdout = sys.stderr
    tasks: queue.Queue[bytes] = queue.Queue()
    busy = threading.Event()

    def read() -> None:
        for line in sys.stdin.buffer:
            if not line.endswith(b"\n"):
                break
            tasks.put(line)
        os._exit(PARENT_GONE if busy.is_set() or not tasks.empty() else 0)

    threading.Thread(target=read, name="lifeline", daemon=True).start()
    while True:
        task = json.loads(tasks.get())
        busy.set()
        reply = answer(task)
        answers.write(json.dumps(reply) + "\n")
        answers.flush()
        busy.clear()


def main(argv: list[str] | None = None) -> int:
    args = argv if argv is not None else sys.argv[1:]
    if args == ["--serve"]:
        return serve()
    out = args[0]
    line = sys.stdin.buffer.readline()
    if not line.endswith(b"\n"):  # the parent died before it had sent the whole task
        os._exit(PARENT_GONE)
    _follow_parent()
    Path(out).write_text(json.dumps(answer(json.loads(line))))
    return 0


if __name__ == "__main__":
    sys.exit(main())
