"""Trial runners that misbehave, for the campaign tests: the trial worker imports them by name
(``campaign_runners:explode_on_cuboids``) with this folder on ``PYTHONPATH``."""

import os

from adagrasp_drake.trial_worker import run_scenario


def explode_on_cuboids(scenario: dict) -> dict:
    """Raise for a cuboid, run any other object's trial for real."""
    if scenario["object"].startswith("cuboid"):
        raise RuntimeError(f"injected failure for {scenario['object']}")
    return run_scenario(scenario)


def die(scenario: dict) -> dict:
    """End the trial's process at once, as a segfault would, without an answer."""
    os._exit(3)
