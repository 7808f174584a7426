"""Where trials run: a trial process lives exactly as long as the process that started it.

The trials are :func:`campaign_runners.sleep`: no simulation, a marker file as each one starts
(which process runs it, and its parent), then a few seconds of sleep.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from campaign_runners import MARKERS, SLEEP_S

TESTS = Path(__file__).resolve().parent


def _env(markers: Path, sleep_s: float, **extra: str) -> dict:
    """This environment, with the test runners importable and told where to announce trials."""
    path = os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")])
    return {**os.environ, "PYTHONPATH": path, MARKERS: str(markers), SLEEP_S: f"{sleep_s:g}",
            **extra}


def _trial_alive(pid: int) -> bool:
    """Whether ``pid`` is a live (not zombie) trial process (Linux /proc)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        command = Path(f"/proc/{pid}/cmdline").read_bytes()
    except (OSError, IndexError):
        return False
    return state != "Z" and b"adagrasp_drake.trial_worker" in command


def _markers(folder: Path) -> list[dict]:
    return [json.loads(p.read_text()) for p in sorted(folder.glob("*.json"))]


def _wait_for(condition, timeout: float, what: str, poll: float = 0.05):
    deadline = time.monotonic() + timeout
    while not (value := condition()):
        assert time.monotonic() < deadline, f"waited {timeout:g} s for {what}"
        time.sleep(poll)
    return value


def _kill(process: subprocess.Popen) -> None:
    """SIGKILL ``process`` and whatever is left of its process group (it leads one of its own)."""
    process.kill()  # nothing if it was reaped already
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    process.wait()


# --- a trial process follows its parent process -------------------------------------------------

CAMPAIGN = """\
import sys, threading, time
from pathlib import Path
from adagrasp_drake.execution import start_trial

task, folder = sys.argv[1], Path(sys.argv[2])
held = []

def start():  # start the trial, wait until its runner runs, end without waiting for the trial
    held.append(start_trial(task, folder / "answer.json", open(folder / "stderr.txt", "wb")))
    deadline = time.monotonic() + 120
    while not list((folder / "markers").glob("*.json")) and time.monotonic() < deadline:
        time.sleep(0.05)

thread = threading.Thread(target=start)
thread.start()
thread.join()
print(held[0].pid, flush=True)
time.sleep(600)
"""
"""A stand-in campaign: starts one trial from a short-lived thread, prints its pid, sleeps."""


def test_a_trial_outlives_the_thread_that_started_it_but_not_its_process(tmp_path):
    """Checked by hand: with the old ``PR_SET_PDEATHSIG`` (set as the worker starts; the thread
    waits until the runner runs, so after that) this failed at "the trial died with the thread
    that started it"; with no lifeline at all, at "the trial to die with its campaign"."""
    (tmp_path / "markers").mkdir()
    task = json.dumps({"runner": "campaign_runners:sleep",
                       "scenario": {"object": "sphere_d72", "strategy": "adaptive", "seed": 1}})
    campaign = subprocess.Popen([sys.executable, "-c", CAMPAIGN, task, str(tmp_path)],
                                env=_env(tmp_path / "markers", 300.0), stdout=subprocess.PIPE,
                                text=True, start_new_session=True)
    try:
        line = campaign.stdout.readline()  # printed once the starting thread has ended
        assert line.strip().isdigit(), "the stand-in campaign did not start its trial"
        trial = int(line)
        (marker,) = _markers(tmp_path / "markers")
        assert (marker["pid"], marker["parent"]) == (trial, campaign.pid)
        deadline = time.monotonic() + 2.0
        while time.monotonic() < deadline:
            assert _trial_alive(trial), "the trial died with the thread that started it"
            time.sleep(0.05)
        os.kill(campaign.pid, signal.SIGKILL)
        campaign.wait()
        _wait_for(lambda: not _trial_alive(trial), 10.0, "the trial to die with its campaign")
        assert not (tmp_path / "answer.json").exists()
    finally:
        _kill(campaign)  # its group holds the trial too, if the test failed
