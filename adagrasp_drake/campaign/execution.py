"""Running a campaign's trials: a local pool or a Dask cluster, results committed as they come.

Trials run in processes apart from this one (:mod:`adagrasp_drake.campaign.worker`), never
raising here: a trial that raises is stored as ``error`` with its message, one past the
wall-clock limit is stopped and stored as ``timeout``, one whose process dies as ``crashed``.
``local`` runs ``workers`` trials at once from threads of this process, each feeding a
long-lived :class:`TrialProcess` (imports once, a fresh diagram per trial, replaced after a
crash, a timeout or :data:`TRIALS_PER_PROCESS` trials); ``dask`` submits each trial, run by
:func:`execute` in a process of its own, to an existing Dask distributed cluster
(``--scheduler tcp://HOST:PORT``; the workers need this package installed) and takes the rows
back here; the scheduler runs a trial whose worker died again on another worker, and only
when it gives up (``KilledWorker``) is the trial stored as ``crashed``. Either way only this
process writes the store, one transaction per trial, and a trial process dies with the process
that started it (:mod:`adagrasp_drake.campaign.worker`).
"""

from __future__ import annotations

import json
import os
import queue
import select
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

from adagrasp_drake.campaign.plan import CampaignConfig, TrialSpec, config_from_json, plan_trials
from adagrasp_drake.sim.identity import campaign_identity
from adagrasp_drake.manifest import run_manifest
from adagrasp_drake.campaign.store import ResultsStore, StoreMismatch, TrialRow, utc_now
from adagrasp_drake.campaign.worker import DEFAULT_RUNNER
from adagrasp_drake.sim.config_data import plain_data
from adagrasp_drake.sim.scenario import scenario_from_data

BACKENDS = ("local", "dask")


def execute(spec: TrialSpec, config_hash: str, time_limit_s: float,
            runner: str = DEFAULT_RUNNER) -> TrialRow:
    """Run ``spec``'s trial in a new process and return its row (never raises)."""
    started, clock = utc_now(), time.monotonic()
    task = json.dumps({"runner": runner, "scenario": plain_data(spec.scenario)})
    with tempfile.TemporaryDirectory(prefix="adagrasp-trial-") as folder:
        out = Path(folder) / "answer.json"
        with open(Path(folder) / "stderr.txt", "w+b") as log:
            process = start_trial(task, out, log)
            try:
                code = process.wait(timeout=time_limit_s)
            except subprocess.TimeoutExpired:
                code = None
            finally:  # stopped at its limit, or if this thread is interrupted
                process.kill()
                process.wait()
                _close(process.stdin)
            if code is None:
                status, result, error = _timed_out(time_limit_s)
            elif out.is_file():
                status, result, error = _answered(out.read_text())
            else:
                status, result, error = _crashed(code, log, 0)
    return make_row(spec, config_hash, started, time.monotonic() - clock, status, result, error)


def start_trial(task: str, out: Path, log) -> subprocess.Popen:
    """Start the trial process of ``task`` (one line of JSON) answering into ``out``, its stderr
    into the binary file ``log``. Its stdin stays open: the process lives while this process
    holds the returned Popen's ``stdin`` (:mod:`adagrasp_drake.campaign.worker`), whichever thread
    started it; close that once the trial has ended."""
    process = subprocess.Popen([sys.executable, "-m", "adagrasp_drake.campaign.worker", str(out)],
                               stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=log)
    try:
        process.stdin.write(task.encode() + b"\n")
        process.stdin.flush()
    except BrokenPipeError:  # it died before reading its task: its exit code will tell
        pass
    return process


TRIALS_PER_PROCESS = 25
"""How many trials a local worker process runs before a fresh one replaces it."""


class TrialProcess:
    """A long-lived trial process (``worker --serve``) that one pool thread feeds trial after
    trial: Python, Drake and the package are imported once, not per trial, and each trial builds
    a diagram of its own. A crash or a timeout ends the process (the trial is stored as such) and
    the next trial starts a fresh one, as does every ``max_trials``-th trial."""

    def __init__(self, max_trials: int = TRIALS_PER_PROCESS):
        if isinstance(max_trials, bool) or not isinstance(max_trials, int) or max_trials < 1:
            raise ValueError(f"trials per process must be an integer >= 1, got {max_trials!r}")
        self.max_trials = max_trials
        self._process: subprocess.Popen | None = None
        self._log = None
        self._ran = 0
        self._pending = b""

    @property
    def pid(self) -> int | None:
        """The running process's id (None before the first trial and after a crash)."""
        return None if self._process is None else self._process.pid

    def execute(self, spec: TrialSpec, config_hash: str, time_limit_s: float,
                runner: str = DEFAULT_RUNNER) -> TrialRow:
        """Run ``spec``'s trial here and return its row (never raises for the trial's sake)."""
        started, clock = utc_now(), time.monotonic()
        if self._process is None or self._ran >= self.max_trials:
            self._start()
        task = json.dumps({"runner": runner, "scenario": plain_data(spec.scenario)})
        log_start = self._log.seek(0, os.SEEK_END)
        self._ran += 1
        try:
            self._process.stdin.write(task.encode() + b"\n")
            self._process.stdin.flush()
        except BrokenPipeError:  # it died before reading the task: the end of its output tells
            pass
        line = self._answer_line(time_limit_s)
        if line is None:
            self.close()
            status, result, error = _timed_out(time_limit_s)
        elif not line:
            status, result, error = _crashed(self.close(), self._log, log_start)
        else:
            status, result, error = _answered(line)
        return make_row(spec, config_hash, started, time.monotonic() - clock, status, result,
                        error)

    def _start(self) -> None:
        self.close()
        if self._log is not None:
            self._log.close()
        self._log = tempfile.TemporaryFile(prefix="adagrasp-trials-")
        self._process = subprocess.Popen(
            [sys.executable, "-m", "adagrasp_drake.campaign.worker", "--serve"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._log)
        self._ran, self._pending = 0, b""

    def _answer_line(self, time_limit_s: float) -> bytes | None:
        """The process's next line of output; b"" if it ended first, None past the limit."""
        deadline = time.monotonic() + time_limit_s
        fd = self._process.stdout.fileno()
        while b"\n" not in self._pending:
            remaining = deadline - time.monotonic()
            if remaining <= 0 or not select.select([fd], [], [], remaining)[0]:
                return None
            chunk = os.read(fd, 1 << 16)
            if not chunk:
                return b""
            self._pending += chunk
        line, self._pending = self._pending.split(b"\n", 1)
        return line

    def close(self) -> int | None:
        """End the process (closing its stdin ends it; killed if it does not end in 5 s); its
        exit code, or None if there was none."""
        process, self._process = self._process, None
        if process is None:
            return None
        _close(process.stdin)
        try:
            code = process.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            process.kill()
            code = process.wait()
        process.stdout.close()
        return code


def _timed_out(time_limit_s: float) -> tuple[str, None, str]:
    return "timeout", None, f"stopped after the {time_limit_s:g} s wall-clock limit"


def _answered(answer: str | bytes) -> tuple[str, dict | None, str | None]:
    """(status, result, error) of a trial process's JSON answer."""
    answer = json.loads(answer)
    return ("done", answer["result"], None) if "result" in answer else (
        "error", None, answer["error"])


def _crashed(code: int | None, log, start: int) -> tuple[str, None, str]:
    """(status, result, error) of a trial process that ended without an answer: its exit code
    and the last lines of its stderr (the binary file ``log``) written since ``start``."""
    log.seek(max(start, log.seek(0, os.SEEK_END) - 4096))
    tail = " ".join(log.read().decode(errors="replace").strip().splitlines()[-3:])
    return "crashed", None, f"the trial process ended with code {code}: {tail}"


def _close(stream) -> None:
    try:
        stream.close()
    except BrokenPipeError:  # the unsent rest of a task whose process died
        pass


def make_row(spec: TrialSpec, config_hash: str, started: str, wall_s: float, status: str,
             result: dict | None, error: str | None) -> TrialRow:
    """The store row of ``spec`` with the given outcome; a trial that did not finish failed
    with its status as the reason."""
    e = spec.scenario.pose_error
    done = status == "done"
    return TrialRow(
        key=spec.key, config_hash=config_hash, object=spec.object, error_range=spec.error_range,
        trial_index=spec.index, strategy=spec.strategy, seed=spec.scenario.seed,
        dx_mm=e.dx_mm, dy_mm=e.dy_mm, dtheta_deg=e.dtheta_deg, status=status,
        success=bool(done and result["success"]),
        failure_reason=result["failure_reason"] if done else status, error=error, result=result,
        started_at=started, finished_at=utc_now(), wall_time_s=round(wall_s, 3),
        sim_time_s=result["sim_time_s"] if done else None, scenario=plain_data(spec.scenario))


@dataclass
class CampaignRun:
    """What one call of :func:`run_campaign` did."""

    planned: int
    already_stored: int
    ran: int
    successes: int
    unfinished: int
    wall_time_s: float


def run_campaign(config: CampaignConfig, store_path: str | Path, *, backend: str = "local",
                 workers: int | None = None, scheduler: str | None = None,
                 progress: bool = True, retry_unfinished: bool = False,
                 allow_identity_change: bool = False,
                 runner: str = DEFAULT_RUNNER, command: str | None = None) -> CampaignRun:
    """Run the trials of ``config`` that ``store_path`` does not hold yet (see the module
    docstring). ``retry_unfinished`` first forgets stored errors, timeouts and crashes.
    Raises ValueError for a bad configuration, backend or worker count, an unreachable
    scheduler, a store of another campaign, or one run under another identity (unless
    ``allow_identity_change``, which the store records), before any trial is written. The run's
    record in the store keeps the backend, the worker count and ``command`` (the command line
    that started it, when given)."""
    config.validate()
    specs = plan_trials(config)
    digest = config.digest()
    pool = open_backend(backend, workers, scheduler)
    manifest = run_manifest(campaign_identity(config))
    manifest["execution"] = {"backend": backend, "workers": getattr(pool, "workers", None),
                             "command": command}
    start = time.monotonic()
    try:
        with ResultsStore(store_path, config_hash=digest, create=True,
                          config_text=config.to_json(),
                          same_campaign=lambda text: config_from_json(text).digest() == digest,
                          ) as store:
            if not allow_identity_change:
                _check_stored_scenarios(store, specs)
            store.begin_run(manifest, allow_identity_change=allow_identity_change)
            if retry_unfinished:
                store.forget(("error", "timeout", "crashed"))
            stored = store.keys()
            todo = [s for s in specs if s.key not in stored]
            bar = _progress(len(specs), len(specs) - len(todo), progress)
            successes = unfinished = ran = 0
            try:
                for row in pool.rows(todo, digest, config.trial_time_limit_s, runner):
                    store.record(row)
                    ran += 1
                    successes += row.success
                    unfinished += row.status != "done"
                    bar.update(1)
                    bar.set_postfix_str(f"success {successes}/{ran}")
            finally:
                bar.close()
    finally:
        pool.close()
    return CampaignRun(len(specs), len(specs) - len(todo), len(todo), successes, unfinished,
                       round(time.monotonic() - start, 3))


def _check_stored_scenarios(store: ResultsStore, specs: list[TrialSpec]) -> None:
    """StoreMismatch unless every stored trial's scenario is the one planned now for its key
    (a trial key names object, range, index and strategy, not the drawn error)."""
    planned = {spec.key: plain_data(spec.scenario) for spec in specs}
    differ = [row.key for row in store.rows() if row.scenario is not None
              and row.key in planned and planned[row.key] != _today(row.scenario)]
    if differ:
        raise StoreMismatch(
            f"results store {str(store.path)!r}: {len(differ)} stored trials have another "
            f"scenario than this campaign plans for their keys (first: {differ[0]}); use a new "
            "store, or resume anyway with --allow-identity-change (recorded in the store)")


def _today(scenario: dict) -> dict:
    """A stored scenario in today's layout, every field filled (as :func:`plain_data` gives a
    planned one); as stored if it no longer loads."""
    try:
        return plain_data(scenario_from_data(scenario))
    except ValueError:
        return scenario


def _progress(total: int, initial: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="trial", disable=not enabled,
                dynamic_ncols=True, file=sys.stderr)


class LocalPool:
    """``workers`` trials at once, each from a thread of this process feeding a
    :class:`TrialProcess` of its own."""

    def __init__(self, workers: int, trials_per_process: int = TRIALS_PER_PROCESS):
        self.workers = workers
        self._processes = [TrialProcess(trials_per_process) for _ in range(workers)]
        self._free: queue.Queue[TrialProcess] = queue.Queue()
        for process in self._processes:
            self._free.put(process)

    def _execute(self, spec: TrialSpec, digest: str, limit: float, runner: str) -> TrialRow:
        process = self._free.get()
        try:
            return process.execute(spec, digest, limit, runner)
        finally:
            self._free.put(process)

    def rows(self, todo: list[TrialSpec], digest: str, limit: float, runner: str):
        """The rows of the ``todo`` trials, in the order they finish."""
        if not todo:
            return
        with ThreadPoolExecutor(max_workers=self.workers) as pool:
            futures = [pool.submit(self._execute, spec, digest, limit, runner)
                       for spec in todo]
            for future in as_completed(futures):
                yield future.result()

    def close(self) -> None:
        for process in self._processes:
            process.close()


class DaskCluster:
    """Trials on an existing Dask distributed cluster; the rows come back to this process."""

    def __init__(self, scheduler: str):
        try:
            from dask.distributed import Client
        except ImportError:
            raise ValueError("the dask backend needs the 'dask' extra: "
                             "pip install 'adagrasp-drake[dask]'") from None
        try:
            self.client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError, ValueError) as error:
            raise ValueError(f"--scheduler {scheduler}: no Dask scheduler answered "
                             f"({' '.join(str(error).split())})") from None

    def rows(self, todo: list[TrialSpec], digest: str, limit: float, runner: str):
        """The rows of the ``todo`` trials, in the order they finish."""
        from dask.distributed import as_completed as dask_completed

        futures = {self.client.submit(execute, spec, digest, limit, runner, pure=False): spec
                   for spec in todo}
        for future in dask_completed(futures):
            try:
                yield future.result()
            except Exception as error:  # not a row: the Dask side failed it
                yield make_row(futures[future], digest, utc_now(), 0.0, "crashed", None,
                               lost_trial_message(error))

    def close(self) -> None:
        self.client.close()


RETRY_HINT = ("run `adagrasp campaign CONFIG --store STORE --backend dask --scheduler ... "
              "--retry-unfinished` to run it again")


def lost_trial_message(error: BaseException) -> str:
    """The stored error of a trial Dask gave up on: what happened and what to do.

    The scheduler runs a task whose worker died on another worker, up to its
    ``distributed.scheduler.allowed-failures`` times (3 by default); past that it fails the task
    with ``KilledWorker``. Any other exception (a worker without this package, the client losing
    the scheduler) also leaves the trial unrun."""
    from dask.distributed import KilledWorker

    if isinstance(error, KilledWorker):
        deaths = error.allowed_failures + 1
        return (f"KilledWorker: Dask gave up after this trial's worker died "
                f"{'once' if deaths == 1 else f'{deaths} times'} (killed, out of memory or its "
                f"machine lost; the scheduler's distributed.scheduler.allowed-failures is "
                f"{error.allowed_failures}); {RETRY_HINT}")
    return (f"{type(error).__name__}: {' '.join(str(error).split())} (the Dask cluster did not "
            f"run this trial); {RETRY_HINT}")


def open_backend(backend: str, workers: int | None, scheduler: str | None):
    """The :class:`LocalPool` or :class:`DaskCluster` asked for; ValueError naming the option
    for a bad one (``workers`` defaults to the machine's cores)."""
    if backend not in BACKENDS:
        raise ValueError(f"--backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    if backend == "dask":
        if not scheduler:
            raise ValueError("--backend dask needs --scheduler tcp://HOST:PORT")
        return DaskCluster(scheduler)
    if scheduler:
        raise ValueError("--scheduler is for --backend dask only")
    workers = (os.cpu_count() or 1) if workers is None else workers
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= 256:
        raise ValueError(f"--workers must be an integer in [1, 256], got {workers!r}")
    return LocalPool(workers)
