"""The local pool's long-lived trial processes: trial after trial in one process, a fresh process
after a crash, a timeout or ``max_trials`` trials, and the same result as a process of its own."""

import os
from pathlib import Path

import pytest

from adagrasp_drake.campaign.execution import TrialProcess, execute
from adagrasp_drake.campaign.plan import CampaignConfig, ErrorRange, plan_trials
from campaign_runners import MARKERS, PREFIX_S, SLEEP_S

TESTS = Path(__file__).resolve().parent
SPECS = plan_trials(CampaignConfig(
    objects=["sphere_d72", "cuboid_50x50x100"], strategies=["adaptive"], trials_per_cell=2,
    seed=3, ranges=[ErrorRange("small", 0.0, 4.0, 3.0)]).validate())


@pytest.fixture
def runners(tmp_path, monkeypatch):
    """The test runners importable by the trial processes, announcing trials in ``tmp_path``."""
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH",
                                                                                   "")]))
    monkeypatch.setenv(MARKERS, str(tmp_path))
    monkeypatch.setenv(SLEEP_S, "0")
    return tmp_path


def _pids(folder: Path) -> list[int]:
    """The process of each announced trial, in the order they started."""
    markers = sorted(folder.glob("*.json"), key=lambda p: p.stat().st_mtime_ns)
    return [int(p.name.split(".")[-2]) for p in markers]


def test_trials_share_a_process_until_max_trials(runners):
    process = TrialProcess(max_trials=2)
    try:
        rows = [process.execute(spec, "hash", 60.0, "campaign_runners:sleep") for spec in SPECS]
    finally:
        process.close()
    assert [row.status for row in rows] == ["done"] * 4
    pids = _pids(runners)
    assert len(pids) == 4 and pids[0] == pids[1] and pids[2] == pids[3] and pids[1] != pids[2]
    assert os.getpid() not in pids


def test_a_crash_or_a_timeout_is_stored_and_the_next_trial_gets_a_fresh_process(runners,
                                                                                 monkeypatch):
    process = TrialProcess()
    try:
        crashed = process.execute(SPECS[0], "hash", 60.0, "campaign_runners:die")
        after_crash = process.execute(SPECS[1], "hash", 60.0, "campaign_runners:sleep")
        monkeypatch.setenv(SLEEP_S, "30")
        process.close()  # the environment reaches the next process
        slow = process.execute(SPECS[2], "hash", 1.0, "campaign_runners:sleep")
        monkeypatch.setenv(SLEEP_S, "0")
        after_timeout = process.execute(SPECS[3], "hash", 60.0, "campaign_runners:sleep")
    finally:
        process.close()
    assert (crashed.status, crashed.result) == ("crashed", None)
    assert "ended with code 3" in crashed.error
    assert (slow.status, slow.error) == ("timeout", "stopped after the 1 s wall-clock limit")
    assert slow.wall_time_s < 30.0  # cut short of its 30 s sleep
    assert after_crash.status == after_timeout.status == "done"
    pids = _pids(runners)
    assert len(pids) == 3 and len(set(pids)) == 3


def test_a_raising_trial_is_an_error_and_its_process_runs_on(runners):
    process = TrialProcess()
    try:
        raised = process.execute(SPECS[0], "hash", 60.0, "campaign_runners:no_such_runner")
        fine = process.execute(SPECS[1], "hash", 60.0, "campaign_runners:sleep")
    finally:
        process.close()
    assert raised.status == "error" and "no_such_runner" in raised.error
    assert fine.status == "done"
    assert len(set(_pids(runners))) == 1


def _reproducible(result: dict) -> dict:
    """A trial's JSON result without what depends on the machine's speed and the run."""
    return {k: v for k, v in result.items()
            if k not in ("wall_time_s", "real_time_factor", "manifest")}


@pytest.mark.slow
def test_a_reused_process_gives_the_result_of_a_fresh_one(runners, monkeypatch):
    monkeypatch.setenv(PREFIX_S, "0.6")
    first, other = SPECS[0], SPECS[2]
    process = TrialProcess()
    try:
        rows = [process.execute(spec, "hash", 600.0, "campaign_runners:prefix")
                for spec in (first, other, first)]
    finally:
        process.close()
    fresh = execute(first, "hash", 600.0, "campaign_runners:prefix")
    assert [row.status for row in rows] + [fresh.status] == ["done"] * 4
    # exact: the same trial in one process or another runs the same floating-point operations
    assert _reproducible(rows[2].result) == _reproducible(rows[0].result) \
        == _reproducible(fresh.result)
    assert _reproducible(rows[1].result) != _reproducible(rows[0].result)
