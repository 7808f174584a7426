"""Trial runners for the campaign tests, ones that misbehave and a quick stand-in for a real trial:
the trial worker imports them by name (``campaign_runners:explode_on_cuboids``) with this folder on
``PYTHONPATH``."""

import json
import os
import time
from pathlib import Path

from adagrasp_drake.campaign.worker import run_scenario

MARKERS = "ADAGRASP_TEST_MARKERS"
"""The folder where :func:`sleep` announces each trial it starts."""
SLEEP_S = "ADAGRASP_TEST_SLEEP_S"
"""How long :func:`sleep` sleeps, s (default 2)."""


def explode_on_cuboids(scenario: dict) -> dict:
    """Raise for a cuboid, run any other object's trial for real."""
    if scenario["object"].startswith("cuboid"):
        raise RuntimeError(f"injected failure for {scenario['object']}")
    return run_scenario(scenario)


def die(scenario: dict) -> dict:
    """End the trial's process at once, as a segfault would, without an answer."""
    os._exit(3)


def trial_name(scenario: dict) -> str:
    """A trial's name in :func:`sleep`'s markers: object, strategy and seed."""
    return f"{scenario['object']}-{scenario['strategy']}-{scenario['seed']}"


def sleep(scenario: dict) -> dict:
    """Write ``$ADAGRASP_TEST_MARKERS/NAME.PID.json`` (the trial's name, its process and that
    process's parent) as the trial starts, sleep ``$ADAGRASP_TEST_SLEEP_S``, and return a made-up
    successful result."""
    folder = os.environ.get(MARKERS)
    if folder:
        marker = Path(folder) / f"{trial_name(scenario)}.{os.getpid()}.json"
        partial = marker.with_suffix(".part")
        partial.write_text(json.dumps({"trial": trial_name(scenario), "pid": os.getpid(),
                                       "parent": os.getppid()}))
        partial.rename(marker)  # whole or not at all for a reader
    time.sleep(float(os.environ.get(SLEEP_S, "2")))
    return {"object": scenario["object"], "strategy": scenario["strategy"], "success": True,
            "failure_reason": None, "sim_time_s": 0.0}


PREFIX_S = "ADAGRASP_TEST_PREFIX_S"
"""How much of the trial :func:`prefix` simulates, s (default 0.6)."""


def prefix(scenario: dict) -> dict:
    """The JSON result of the first ``$ADAGRASP_TEST_PREFIX_S`` of the real trial (a short
    simulation, judged as unfinished)."""
    from adagrasp_drake.sim.scenario import scenario_from_data
    from adagrasp_drake.sim.trial import simulate_trial

    until = float(os.environ.get(PREFIX_S, "0.6"))
    return simulate_trial(scenario_from_data(scenario), until=until).result.to_json()
