"""Where trials run: a trial process lives exactly as long as the process that started it, and a
campaign on a real Dask cluster (a scheduler and two workers, separate processes on 127.0.0.1)
loses no trial when a worker is killed in the middle of one.

The trials are :func:`campaign_runners.sleep`: no simulation, a marker file as each one starts
(which process runs it, and its parent), then a few seconds of sleep.
"""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from datetime import datetime, timezone
from pathlib import Path

import pytest

from adagrasp_drake.campaign.plan import CampaignConfig, ErrorRange, plan_trials
from adagrasp_drake.campaign.execution import run_campaign
from adagrasp_drake.campaign.store import ResultsStore
from adagrasp_drake.sim.config_data import plain_data
from campaign_runners import MARKERS, SLEEP_S, trial_name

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
    return state != "Z" and b"adagrasp_drake.campaign.worker" in command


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
from adagrasp_drake.campaign.execution import start_trial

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


# --- a real Dask cluster ------------------------------------------------------------------------

LOCAL_HTTP = ("--no-dashboard", "--dashboard-address", "127.0.0.1:0")
"""The HTTP server (health, metrics) that runs even without a dashboard: on 127.0.0.1 too."""


class Cluster:
    """A ``dask scheduler`` and two ``dask worker`` processes (no nanny: a killed worker stays
    dead), each in a process group of its own, logging into ``folder``."""

    def __init__(self, folder: Path, env: dict):
        self.folder, self.env, self.processes = folder, env, []

    def start(self) -> None:
        folder, info = self.folder, self.folder / "scheduler.json"
        self._start("scheduler", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                    "--port", "0", "--scheduler-file", str(info), *LOCAL_HTTP)
        _wait_for(lambda: info.is_file() and info.stat().st_size, 60.0, "the scheduler", 0.1)
        self.address = json.loads(info.read_text())["address"]
        self.workers = [self._start(f"worker{i}", "distributed.cli.dask_worker", self.address,
                                    "--nthreads", "1", "--no-nanny", *LOCAL_HTTP,
                                    "--host", "127.0.0.1", "--name", f"worker{i}",
                                    "--memory-limit", "0",
                                    "--local-directory", str(folder / f"worker{i}"))
                        for i in range(2)]
        from dask.distributed import Client

        with Client(self.address, timeout="60s") as client:
            client.wait_for_workers(2, timeout=120)

    def _start(self, name: str, module: str, *args: str) -> subprocess.Popen:
        with open(self.folder / f"{name}.log", "wb") as log:
            process = subprocess.Popen([sys.executable, "-m", module, *args], env=self.env,
                                       stdout=log, stderr=subprocess.STDOUT,
                                       start_new_session=True)
        self.processes.append(process)
        return process

    def logs(self) -> str:
        return "\n".join(f"--- {p.name}\n" + p.read_text()[-3000:]
                         for p in sorted(self.folder.glob("*.log")))

    def close(self) -> None:
        for process in self.processes:
            _kill(process)


@pytest.fixture
def start_cluster(tmp_path):
    """``start_cluster(allowed_failures)``: a :class:`Cluster` whose scheduler gives up on a task
    after that many of its workers died; every process is killed at the end, pass or fail."""
    clusters = []

    def start(allowed_failures: int) -> Cluster:
        folder = tmp_path / f"cluster{len(clusters)}"
        folder.mkdir()
        (folder / "markers").mkdir()
        env = _env(folder / "markers", 3.0,
                   DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES=str(allowed_failures))
        clusters.append(Cluster(folder, env))
        clusters[-1].start()
        return clusters[-1]

    yield start
    for cluster in clusters:
        cluster.close()


CONFIG = CampaignConfig(objects=["sphere_d72", "cuboid_50x50x100"],
                        strategies=["force_coordination", "adaptive"], trials_per_cell=1, seed=3,
                        ranges=[ErrorRange("small", 0.0, 4.0, 3.0)], trial_time_limit_s=120.0)
KEYS = {trial_name(plain_data(s.scenario)): s.key for s in plan_trials(CONFIG.validate())}


def _campaign_killing_a_worker(cluster: Cluster, store: Path, **options):
    """Run the campaign on ``cluster``, SIGKILL the worker of the first trial to start while it
    runs, and check that trial's process died with it: (the run, the killed trial's marker and
    the kill's time ``at``)."""
    outcome = {}

    def campaign():
        try:
            outcome["run"] = run_campaign(CONFIG, store, backend="dask",
                                          scheduler=cluster.address, progress=False,
                                          runner="campaign_runners:sleep", **options)
        except BaseException as error:  # reported by the test's thread
            outcome["error"] = error

    thread = threading.Thread(target=campaign, daemon=True)
    thread.start()
    markers = cluster.folder / "markers"
    first = _wait_for(lambda: _markers(markers) or "error" in outcome, 120.0, "a trial to start")
    assert "error" not in outcome, outcome["error"]
    killed = first[0]
    worker = next(w for w in cluster.workers if w.pid == killed["parent"])
    assert _trial_alive(killed["pid"]), "the trial ended before its worker could be killed"
    killed["at"] = datetime.now(timezone.utc)
    os.kill(worker.pid, signal.SIGKILL)
    worker.wait()
    _wait_for(lambda: not _trial_alive(killed["pid"]), 10.0, "the trial to die with its worker")
    thread.join(300.0)
    assert not thread.is_alive(), "the campaign did not end in 300 s\n" + cluster.logs()
    assert "error" not in outcome, outcome["error"]
    return outcome["run"], killed


def _stored(store: Path) -> dict:
    with ResultsStore(store) as s:
        rows = s.rows()
    assert len({r.key for r in rows}) == len(rows)
    return {r.key: r for r in rows}


@pytest.mark.slow
def test_a_trial_whose_worker_is_killed_runs_again_on_the_other(start_cluster, tmp_path):
    cluster = start_cluster(allowed_failures=3)  # distributed's default
    store = tmp_path / "s.sqlite"
    run, killed = _campaign_killing_a_worker(cluster, store)
    assert (run.planned, run.ran, run.unfinished) == (4, 4, 0)
    rows = _stored(store)
    assert set(rows) == set(KEYS.values())
    assert all(r.status == "done" and r.success for r in rows.values())
    assert datetime.fromisoformat(rows[KEYS[killed["trial"]]].started_at) > killed["at"]
    attempts = [m for m in _markers(cluster.folder / "markers") if m["trial"] == killed["trial"]]
    survivor = next(w.pid for w in cluster.workers if w.pid != killed["parent"])
    assert sorted(m["parent"] for m in attempts) == sorted([killed["parent"], survivor])
    assert {m["parent"] for m in _markers(cluster.folder / "markers")} <= {
        killed["parent"], survivor}


@pytest.mark.slow
def test_a_trial_dask_gives_up_on_is_crashed_until_retry_unfinished(start_cluster, tmp_path):
    cluster = start_cluster(allowed_failures=0)  # the first lost worker fails its tasks
    store = tmp_path / "s.sqlite"
    run, killed = _campaign_killing_a_worker(cluster, store)
    rows = _stored(store)
    assert set(rows) == set(KEYS.values()) and run.ran == 4
    lost = rows[KEYS[killed["trial"]]]
    assert (lost.status, lost.failure_reason, lost.success) == ("crashed", "crashed", False)
    crashed = [r for r in rows.values() if r.status == "crashed"]
    assert run.unfinished == len(crashed) and all(
        r.status == "done" for r in rows.values() if r.status != "crashed")
    for row in crashed:  # the running trial, and any queued on the same worker
        assert row.error.startswith("KilledWorker: Dask gave up after this trial's worker "
                                    "died once")
        assert "--retry-unfinished" in row.error
    again = run_campaign(CONFIG, store, backend="dask", scheduler=cluster.address,
                         progress=False, runner="campaign_runners:sleep", retry_unfinished=True)
    assert (again.already_stored, again.ran, again.unfinished) == (4 - len(crashed),
                                                                    len(crashed), 0)
    assert all(r.status == "done" for r in _stored(store).values())
