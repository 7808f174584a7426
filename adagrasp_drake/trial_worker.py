"""One campaign trial in a process of its own: ``python -m adagrasp_drake.trial_worker OUT PARENT``.

Reads ``{"runner": "module:function", "scenario": {...}}`` (JSON) on stdin, calls the runner on
the scenario and writes ``{"result": ...}`` to the file ``OUT``, or ``{"error": "..."}`` if it
raised. A process per trial keeps a crash or a hang from taking the campaign with it: the
campaign stops it at its time limit. The worker dies with ``PARENT`` (Linux), so killing a
campaign, even with ``kill -9``, leaves no trial running.
"""

from __future__ import annotations

import importlib
import json
import os
import signal
import sys
from pathlib import Path

DEFAULT_RUNNER = "adagrasp_drake.trial_worker:run_scenario"


def run_scenario(scenario: dict) -> dict:
    """Run the trial of ``scenario`` (a ``dataclasses.asdict`` of a Scenario); its JSON result."""
    from pydrake.common.yaml import yaml_load_typed

    from adagrasp_drake.scenario import Scenario
    from adagrasp_drake.trial import run_trial

    loaded = yaml_load_typed(schema=Scenario, data=json.dumps(scenario)).validate()
    result, _ = run_trial(loaded)
    return result.to_json()


def resolve(runner: str):
    """The function named ``module:function``."""
    module, _, name = runner.partition(":")
    if not module or not name:
        raise ValueError(f"runner must be 'module:function', got {runner!r}")
    return getattr(importlib.import_module(module), name)


def _die_with_parent(parent: int) -> None:
    """Ask Linux to kill this process when its parent dies; exit if it is already gone."""
    if sys.platform.startswith("linux"):
        import ctypes

        PR_SET_PDEATHSIG = 1
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    if os.getppid() != parent:
        os._exit(1)


def main(argv: list[str] | None = None) -> int:
    out, parent = (argv if argv is not None else sys.argv[1:])[:2]
    _die_with_parent(int(parent))
    task = json.loads(sys.stdin.read())
    try:
        answer = {"result": resolve(task["runner"])(task["scenario"])}
    except Exception as error:  # the trial's failure is the campaign's record, not a crash
        answer = {"error": f"{type(error).__name__}: {' '.join(str(error).split())}"}
    Path(out).write_text(json.dumps(answer))
    return 0


if __name__ == "__main__":
    sys.exit(main())
