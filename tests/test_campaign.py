"""Campaigns: the plan of trials, the results store, the backends, resuming after kill -9, the
report, and refusing bad configurations.

The real trials run once per module on a tiny campaign (two objects, one small range, one trial
per cell, both default strategies, a short hold and shake): ``uninterrupted`` is the store that
the manifest, replay and report tests read. ``short_uninterrupted`` is the same campaign with
trials that give up early in the pre-grasp (:data:`campaigns.SHORT`): the reference that the
resumed run and the Dask backend must reproduce, timings aside.
"""

import json
import math
import os
import signal
import sqlite3
import subprocess
import sys
import time
from dataclasses import replace
from types import SimpleNamespace
from pathlib import Path

import pytest

from adagrasp_drake import cli, objects
from adagrasp_drake.campaign.plan import (
    PAPER_OBJECTS,
    CampaignConfig,
    ErrorRange,
    draw_error,
    load_campaign,
    object_ranges,
    plan_trials,
)
from adagrasp_drake.grasp.compensation import rule_for
from adagrasp_drake.campaign.execution import execute, run_campaign
from adagrasp_drake.paths import diagrams_dir
from adagrasp_drake.campaign.report import csv_text, markdown, summarize, write_report
from adagrasp_drake.campaign.store import ResultsStore, StoreMismatch
from campaign_runners import SLEEP_S
from campaigns import SHORT
from campaigns import write_campaign as _write

TESTS = Path(__file__).resolve().parent
TIMING = ("wall_time_s", "real_time_factor")


def _results(store: Path) -> dict:
    """key -> (status, the result JSON without its timings) of every stored trial."""
    with ResultsStore(store) as s:
        return {r.key: (r.status, {k: v for k, v in (r.result or {}).items() if k not in TIMING})
                for r in s.rows()}


# --- the plan -----------------------------------------------------------------------------------

def test_the_paper_campaign_plans_15_objects_3_ranges_6_trials_2_strategies():
    config = load_campaign(diagrams_dir() / "campaign_paper.yaml")
    specs = plan_trials(config)
    assert config.objects == list(PAPER_OBJECTS) and len(specs) == 15 * 3 * 6 * 2
    assert len({s.key for s in specs}) == len(specs)
    shapes = {type(__import__("adagrasp_drake.objects").objects.get(n)).__name__
              for n in config.objects}
    assert shapes == {"Sphere", "Cylinder", "Cuboid", "Frustum"}


def test_every_strategy_meets_the_same_error_and_seed():
    specs = plan_trials(CampaignConfig(objects=["sphere_d72", "cuboid_50x50x100"],
                                       strategies=["impedance", "force_coordination", "adaptive"],
                                       trials_per_cell=2).validate())
    by_trial = {}
    for s in specs:
        by_trial.setdefault((s.object, s.error_range, s.index), set()).add(
            (s.scenario.pose_error.dx_mm, s.scenario.pose_error.dy_mm,
             s.scenario.pose_error.dtheta_deg, s.scenario.seed))
    assert len(by_trial) == 2 * 3 * 2 and all(len(v) == 1 for v in by_trial.values())


def test_a_trial_error_depends_on_its_own_coordinates_only():
    small = CampaignConfig(objects=["cuboid_50x50x100"], trials_per_cell=3, seed=5)
    large = CampaignConfig(objects=["sphere_d72", "cuboid_50x50x100"], trials_per_cell=4, seed=5)
    a = {s.key: s.scenario for s in plan_trials(small.validate())}
    b = {s.key: s.scenario for s in plan_trials(large.validate())}
    # exact: draw_error is the same function on the same coordinates, in one process
    assert a and all(b[k] == v for k, v in a.items())
    other_seed = {s.key: s.scenario for s in plan_trials(replace(small, seed=6).validate())}
    assert all(other_seed[k].pose_error != v.pose_error for k, v in a.items()
               if v.pose_error.dx_mm != 0.0)


def test_errors_lie_in_their_range_with_angles_clipped_to_the_symmetry():
    config = CampaignConfig(objects=["sphere_d72", "cuboid_50x50x100", "prism_s50_h120"],
                            trials_per_cell=40,
                            ranges=[ErrorRange("band", 10.0, 20.0, 90.0)]).validate()
    headings = []
    for s in plan_trials(config):
        e = s.scenario.pose_error
        shift = (e.dx_mm ** 2 + e.dy_mm ** 2) ** 0.5
        assert 10.0 - 2e-3 <= shift <= 20.0 + 2e-3
        limit = {"sphere_d72": 0.0, "cuboid_50x50x100": 45.0, "prism_s50_h120": 60.0}[s.object]
        assert abs(e.dtheta_deg) <= limit
        headings.append(__import__("math").atan2(e.dy_mm, e.dx_mm))
    assert min(headings) < -2.5 and max(headings) > 2.5  # directions all round
    cuboid = [abs(s.scenario.pose_error.dtheta_deg) for s in plan_trials(config)
              if s.object == "cuboid_50x50x100"]
    assert max(cuboid) > 30.0


def test_default_ranges_follow_the_compensation_rule():
    rule = rule_for("cuboid_50x50x100")
    small, medium, large = object_ranges("cuboid_50x50x100", CampaignConfig())
    # exact: the rule's numbers pass through min() unchanged, and degrees(pi / 4) is one IEEE
    # multiplication giving 45.0; a rotating body's angle is round(u * 0.0, 3) + 0.0 = 0.0
    assert (small.shift_min_mm, small.shift_max_mm) == (0.0, rule.eps1_mm)
    assert (medium.shift_min_mm, medium.shift_max_mm) == (rule.eps1_mm, rule.eps2_mm)
    assert (large.shift_min_mm, large.shift_max_mm) == (rule.eps2_mm, 50.0)
    assert small.angle_max_deg == rule.theta_eps_deg and large.angle_max_deg == 45.0
    error, _ = draw_error(CampaignConfig(), "sphere_d72",
                          object_ranges("sphere_d72", CampaignConfig())[2], 0)
    assert error.dtheta_deg == 0.0
    assert (error.dx_mm ** 2 + error.dy_mm ** 2) ** 0.5 > rule_for("sphere_d72").eps2_mm


# --- bad configurations -------------------------------------------------------------------------

@pytest.mark.parametrize("text, field", [
    ("objects: [teapot]\n", "objects[0]"),
    ("objects: []\n", "objects"),
    ("objects: [sphere_d72, sphere_d72]\n", "objects"),
    ("objects: sphere_d72\n", "objects"),
    ("strategies: [grab]\n", "strategies[0]"),
    ("trials_per_cell: 0\n", "trials_per_cell"),
    ("trials_per_cell: 2.5\n", "trials_per_cell"),
    ("seed: -1\n", "seed"),
    ("trial_time_limit_s: .nan\n", "trial_time_limit_s"),
    ("ranges: [{name: r, shift_min_mm: 10, shift_max_mm: 5}]\n", "ranges[0] is empty"),
    ("ranges: [{name: r, shift_min_mm: -1, shift_max_mm: 5}]\n", "ranges[0].shift_min_mm"),
    ("ranges: [{name: r, shift_min_mm: 0, shift_max_mm: 80}]\n", r"ranges\[0\].shift_max_mm"),
    ("ranges: [{name: r, shift_max_mm: 5, angle_max_deg: .nan}]\n", "ranges[0].angle_max_deg"),
    ("ranges: [{name: '', shift_max_mm: 5}]\n", "ranges[0].name"),
    ("ranges: [{name: r, shift_max_mm: 5, width: 3}]\n", "ranges[0].width"),
    ("ranges: [{name: a}, {name: a}]\n", "distinct names"),
    ("colour: red\n", "unknown key colour"),
    ("scenario: {object: sphere_d40}\n", "scenario.object is set per trial"),
    ("scenario: {controller: {contact_force_n: 99}}\n", "scenario: controller.contact_force_n"),
    ("scenario: {sequence: {hold_ss: 1}}\n", "scenario.sequence.hold_ss"),
    ("objects: [sphere_d72\n", "campaign file"),
])
def test_a_bad_campaign_exits_2_naming_the_field_and_writes_no_store(tmp_path, capsys, text,
                                                                      field):
    config = _write(tmp_path, text, "bad.yaml")
    store = tmp_path / "bad.sqlite"
    assert cli.main(["campaign", str(config), "--store", str(store), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("adagrasp: error: ") and err.count("\n") == 1
    assert field.replace("\\", "") in err or __import__("re").search(field, err)
    assert not store.exists()


@pytest.mark.parametrize("argv, message", [
    (["--workers", "0"], "--workers"),
    (["--backend", "ray"], "--backend"),
    (["--backend", "dask"], "--scheduler"),
    (["--scheduler", "tcp://127.0.0.1:1"], "--scheduler is for --backend dask"),
])
def test_bad_execution_options_exit_2_and_write_no_store(tmp_path, capsys, argv, message):
    store = tmp_path / "s.sqlite"
    assert cli.main(["campaign", str(_write(tmp_path)), "--store", str(store), *argv]) == 2
    assert message in capsys.readouterr().err and not store.exists()


# --- the store ----------------------------------------------------------------------------------

def test_a_store_refuses_another_campaign_and_files_that_are_no_store(tmp_path):
    path = tmp_path / "s.sqlite"
    ResultsStore(path, config_hash="aaaa", config_text="{}", create=True).close()
    with pytest.raises(StoreMismatch, match="holds another campaign"):
        ResultsStore(path, config_hash="bbbb", create=True)
    junk = tmp_path / "junk.sqlite"
    junk.write_text("not a database, just text\n" * 100)
    with pytest.raises(StoreMismatch, match="is not a results store"):
        ResultsStore(junk, config_hash="aaaa", create=True)
    with pytest.raises(StoreMismatch, match="does not exist"):
        ResultsStore(tmp_path / "missing.sqlite")


# --- failures inside trials ---------------------------------------------------------------------

@pytest.mark.slow
def test_a_raising_trial_is_stored_as_error_and_the_others_still_run(tmp_path, monkeypatch):
    monkeypatch.setenv("PYTHONPATH",
                       os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")]))
    config = load_campaign(_write(tmp_path, SHORT))
    config = replace(config, strategies=["force_coordination"])
    store = tmp_path / "s.sqlite"
    run = run_campaign(config, store, workers=2, progress=False,
                       runner="campaign_runners:explode_on_cuboids")
    assert (run.planned, run.ran, run.unfinished) == (2, 2, 1)
    with ResultsStore(store) as s:
        rows = {r.object: r for r in s.rows()}
    cuboid, sphere = rows["cuboid_50x50x100"], rows["sphere_d72"]
    assert cuboid.status == "error" and cuboid.failure_reason == "error" and not cuboid.success
    assert cuboid.error == "RuntimeError: injected failure for cuboid_50x50x100"
    assert sphere.status == "done" and sphere.result["object"] == "sphere_d72"
    assert sphere.success == sphere.result["success"]


def test_a_trial_past_its_time_limit_or_whose_process_dies_is_stored_as_such(tmp_path,
                                                                            monkeypatch):
    monkeypatch.setenv("PYTHONPATH",
                       os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")]))
    monkeypatch.setenv(SLEEP_S, "600")
    spec = plan_trials(load_campaign(_write(tmp_path)))[0]
    slow = execute(spec, "hash", time_limit_s=1.0, runner="campaign_runners:sleep")
    assert (slow.status, slow.failure_reason, slow.success) == ("timeout", "timeout", False)
    # cut short: the trial would have slept 600 s (no bound on how fast this machine is)
    assert "1 s wall-clock limit" in slow.error and 1.0 <= slow.wall_time_s < 600.0
    dead = execute(spec, "hash", time_limit_s=60.0, runner="campaign_runners:die")
    assert (dead.status, dead.failure_reason) == ("crashed", "crashed")
    assert "ended with code 3" in dead.error


# --- real campaigns: the reference, resume after kill -9, the Dask backend ----------------------

@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    folder = tmp_path_factory.mktemp("uninterrupted")
    config = _write(folder)
    store = folder / "tiny.sqlite"
    assert cli.main(["campaign", str(config), "--store", str(store), "--workers", "2",
                     "--no-progress"]) == 0
    return store


@pytest.fixture(scope="module")
def short_uninterrupted(tmp_path_factory):
    folder = tmp_path_factory.mktemp("short")
    store = folder / "tiny.sqlite"
    run = run_campaign(load_campaign(_write(folder, SHORT)), store, workers=2, progress=False)
    assert (run.ran, run.unfinished) == (4, 0)
    return store


@pytest.mark.slow
def test_the_campaign_stores_every_planned_trial_once(uninterrupted):
    planned = {s.key for s in plan_trials(load_campaign(_write(uninterrupted.parent)))}
    results = _results(uninterrupted)
    assert set(results) == planned and len(planned) == 4
    assert all(status == "done" for status, _ in results.values())
    with sqlite3.connect(uninterrupted) as db:
        assert db.execute("SELECT COUNT(*), COUNT(DISTINCT key) FROM trials").fetchone() == (4, 4)
        hashes = {h for (h,) in db.execute("SELECT config_hash FROM trials")}
    assert hashes == {load_campaign(_write(uninterrupted.parent)).digest()}


@pytest.mark.slow
def test_a_campaign_killed_with_sigkill_resumes_to_the_same_results(short_uninterrupted,
                                                                    tmp_path):
    config = _write(tmp_path, SHORT)
    store = tmp_path / "tiny.sqlite"
    command = [sys.executable, "-m", "adagrasp_drake.cli", "campaign", str(config), "--store",
               str(store), "--workers", "1", "--no-progress"]
    process = subprocess.Popen(command, start_new_session=True, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 600.0
    try:
        while not (store.exists() and _count(store) >= 1):
            assert process.poll() is None, "the campaign ended before it could be killed"
            assert time.monotonic() < deadline, "no trial finished in 600 s"
            time.sleep(0.2)
    finally:
        os.kill(process.pid, signal.SIGKILL)  # the campaign only: its trial must die with it
        process.wait()
    deadline = time.monotonic() + 30.0
    while _session_members(process.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _session_members(process.pid), "a trial process outlived its campaign"
    before = _results(store)
    assert 1 <= len(before) < 4
    with ResultsStore(store) as s:
        started = {r.key: r.started_at for r in s.rows()}
    again = subprocess.run(command[:-3] + ["--workers", "2", "--no-progress"],
                           capture_output=True, text=True, timeout=900)
    assert again.returncode == 0, again.stderr
    assert f"{len(before)} already stored, {4 - len(before)} run now" in again.stdout
    # exact: a trial is a deterministic function of its seeded scenario, and both stores were
    # computed by the same code on this machine (timings left out)
    assert _results(store) == _results(short_uninterrupted)
    with ResultsStore(store) as s:
        assert all(started[r.key] == r.started_at for r in s.rows() if r.key in started)


def _session_members(session: int) -> list[int]:
    """The live processes of a session (Linux /proc)."""
    members = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        if int(fields[3]) == session and fields[0] != "Z":
            members.append(int(stat.parent.name))
    return members


def _count(store: Path) -> int:
    try:
        with sqlite3.connect(store, timeout=5.0) as db:
            return db.execute("SELECT COUNT(*) FROM trials").fetchone()[0]
    except sqlite3.OperationalError:  # the schema is not there yet
        return 0


@pytest.mark.slow
def test_the_dask_backend_gives_the_rows_of_the_local_one(short_uninterrupted, tmp_path):
    from dask.distributed import LocalCluster

    store = tmp_path / "dask.sqlite"
    with LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1",
                      dashboard_address=None, processes=True) as cluster:
        run = run_campaign(load_campaign(_write(tmp_path, SHORT)), store, backend="dask",
                           scheduler=cluster.scheduler_address, progress=False)
    assert (run.planned, run.ran) == (4, 4)
    assert _results(store) == _results(short_uninterrupted)  # exact: as in the resume test


@pytest.mark.slow
def test_every_stored_trial_keeps_its_scenario_and_the_manifest_of_what_ran_it(uninterrupted):
    from adagrasp_drake.sim.config_data import plain_data

    from adagrasp_drake.sim.identity import campaign_identity, digest
    from adagrasp_drake.manifest import run_manifest

    config = load_campaign(_write(uninterrupted.parent))
    planned = {spec.key: spec for spec in plan_trials(config)}
    with ResultsStore(uninterrupted) as s:
        rows, runs, stored_identity = s.rows(), s.runs(), s.identity
    assert stored_identity == campaign_identity(config)
    assert len(runs) == 1
    recorded = dict(runs[0].manifest)
    config_path = uninterrupted.parent / "tiny.yaml"
    assert recorded.pop("execution") == {
        "backend": "local", "workers": 2,
        "command": f"adagrasp campaign {config_path} --store {uninterrupted} --workers 2 "
                   "--no-progress"}
    assert recorded == run_manifest(stored_identity)
    here = run_manifest()
    for row in rows:
        assert row.scenario == plain_data(planned[row.key].scenario)
        manifest = row.result["manifest"]
        assert manifest["identity"]["scenario"] == digest(row.scenario)
        for name in ("package", "git", "python", "drake", "numpy", "scipy", "cpu", "platform"):
            assert manifest[name] == here[name], name


@pytest.mark.slow
def test_replay_reruns_a_stored_trial_and_says_it_reproduced(uninterrupted, tmp_path, capsys):
    key = "sphere_d72/small/0/adaptive"
    plot = tmp_path / "replay.png"
    assert cli.main(["replay", str(uninterrupted), key, "--plot", str(plot), "--json"]) == 0
    captured = capsys.readouterr()
    assert f"{key}: reproduced (outcome, failure reason, final dQ)" in captured.err
    with ResultsStore(uninterrupted) as s:
        stored = next(r for r in s.rows() if r.key == key).result
    again = json.loads(captured.out)
    for name in ("success", "failure_reason", "final_dq", "object_lift_mm", "estimates"):
        assert again[name] == stored[name], name  # exact: the same trial, code and machine
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# --- the report ---------------------------------------------------------------------------------

@pytest.mark.slow
def test_the_report_counts_what_the_store_holds(uninterrupted, tmp_path, capsys):
    assert cli.main(["report", str(uninterrupted), "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    with sqlite3.connect(uninterrupted) as db:
        counts = {(o, r, s): (n, k) for o, r, s, n, k in db.execute(
            "SELECT object, error_range, strategy, COUNT(*), SUM(success) FROM trials "
            "GROUP BY object, error_range, strategy")}
        total = db.execute("SELECT strategy, COUNT(*), SUM(success) FROM trials "
                           "GROUP BY strategy").fetchall()
    lines = (tmp_path / "tiny.csv").read_text().splitlines()
    assert lines[0] == ("object,shape,range,strategy,trials,successes,success_rate,wilson_low,"
                        "wilson_high,unfinished")
    cells = {tuple(line.split(",")[i] for i in (0, 2, 3)): line.split(",") for line in lines[1:]}
    for key, (n, k) in counts.items():
        assert (int(cells[key][4]), int(cells[key][5])) == (n, k)
        assert f"| {key[0]} | {key[1]} |" in out
    for strategy, n, k in total:
        assert (int(cells["all", "all", strategy][4]),
                int(cells["all", "all", strategy][5])) == (n, k)
    assert f"4 trials stored of the 4 planned, read from `{uninterrupted}`" in out
    config = uninterrupted.parent / "tiny.yaml"
    assert (f"local backend, 2 workers: `adagrasp campaign {config} --store {uninterrupted} "
            "--workers 2 --no-progress`") in out
    assert (tmp_path / "tiny.md").read_text() == out.split("\nwrote ")[0].rstrip("\n") + "\n"
    assert (tmp_path / "tiny.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_the_report_of_unfinished_trials_counts_them_as_failures(uninterrupted, tmp_path):
    from adagrasp_drake.campaign.execution import make_row

    with ResultsStore(uninterrupted) as s:
        rows = s.rows()
    spec = next(sp for sp in plan_trials(load_campaign(_write(tmp_path)))
                if sp.key == rows[0].key)
    lost = make_row(spec, rows[0].config_hash, rows[0].started_at, 2.0, "timeout", None, "slow")
    summary = summarize([lost] + rows[1:])
    cell = summary.total(object=spec.object, error_range="small", strategy=spec.strategy)
    assert (cell.trials, cell.successes, cell.unfinished) == (1, 0, 1)
    assert "timeout 1" in markdown(summary)
    shape = type(__import__("adagrasp_drake.objects").objects.get(spec.object)).__name__.lower()
    # exact: 0 of 1 has the Wilson interval [0, z^2 / (1 + z^2)] = [0, 0.7935]
    assert (f"{spec.object},{shape},small,{spec.strategy},1,0,0.0000,0.0000,0.7935,1"
            in csv_text(summary))
    write_report(summary, tmp_path, "partial")
    assert (tmp_path / "partial.png").stat().st_size > 1000


def test_a_store_with_no_trials_gives_no_report(tmp_path, capsys):
    path = tmp_path / "empty.sqlite"
    ResultsStore(path, config_hash="x", config_text="", create=True).close()
    assert cli.main(["report", str(path)]) == 2
    assert "holds no trials" in capsys.readouterr().err
    assert cli.main(["report", str(tmp_path / "nope.sqlite")]) == 2


def test_the_report_states_the_configuration_and_each_objects_rule_ranges(tmp_path):
    from adagrasp_drake.campaign.plan import object_ranges
    from adagrasp_drake.campaign.report import configuration_lines

    bands = configuration_lines(load_campaign(_write(tmp_path)))
    assert bands[0] == "- objects (2): sphere_d72, cuboid_50x50x100"
    assert bands[1] == ("- strategies: force_coordination, adaptive; 1 trials per object, "
                        "range and strategy; seed 11")
    assert bands[2] == "- ranges: small Δp 0-4 mm, turns of non-rotating bodies within ±3°"
    rules = load_campaign(_write(tmp_path, "objects: [sphere_d72, block_31x62x100]\n", "r.yaml"))
    text = configuration_lines(rules)[2]
    for name in rules.objects:
        small, medium, large = object_ranges(name, rules)
        assert f"{name} {small.shift_min_mm:g}-{small.shift_max_mm:g}" in text
        assert f"{medium.shift_min_mm:g}-{medium.shift_max_mm:g}" in text
        assert large.shift_max_mm == 50.0
    assert "block_31x62x100 0-" in text and "°)" in text  # a non-rotating body's turns


def test_the_estimation_error_takes_each_component_from_its_first_estimate():
    from adagrasp_drake.campaign.report import first_estimate

    angle_then_position = [{"dx_mm": None, "dy_mm": None, "dtheta_deg": 29.0},
                           {"dx_mm": -5.2, "dy_mm": 4.9, "dtheta_deg": 30.5},
                           {"dx_mm": -5.0, "dy_mm": 5.0, "dtheta_deg": 30.0}]
    assert first_estimate(angle_then_position) == {"dx_mm": -5.2, "dy_mm": 4.9, "dtheta_deg": 29.0}
    assert first_estimate([{"dx_mm": None, "dy_mm": 1.0, "dtheta_deg": None}]) == {
        "dx_mm": None, "dy_mm": 1.0, "dtheta_deg": None}


def test_an_angle_error_is_taken_modulo_the_bodys_symmetry_period():
    from adagrasp_drake.campaign.report import ErrorStats, _add_estimate

    stats = ErrorStats()
    truth = {"dx_mm": 1.0, "dy_mm": 0.0, "dtheta_deg": -89.5}
    # a cuboid (period 180 deg): an estimate of +90.1 deg stands 0.4 deg from the truth
    _add_estimate(stats, {"dx_mm": 4.0, "dy_mm": 4.0, "dtheta_deg": 90.1}, truth, math.pi)
    # a square cuboid (period 90 deg): -44 deg is 45.5 deg from the truth, wrapped to 44.5
    _add_estimate(stats, {"dx_mm": 1.0, "dy_mm": 0.0, "dtheta_deg": -44.0}, truth, math.pi / 2)
    # a rotating body: no turn to compare
    _add_estimate(stats, {"dx_mm": 1.0, "dy_mm": 0.0, "dtheta_deg": 10.0}, truth, None)
    assert stats.position_mm == pytest.approx([5.0, 0.0, 0.0], abs=1e-12)
    assert stats.angle_deg == pytest.approx([0.4, 44.5], abs=1e-9)


def test_the_wilson_interval_matches_its_closed_form_and_stays_in_zero_one():
    from adagrasp_drake.campaign.report import wilson_interval

    low, high = wilson_interval(5, 10)
    assert (low, high) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    assert wilson_interval(0, 6)[0] == 0.0 and wilson_interval(6, 6)[1] == 1.0
    assert wilson_interval(6, 6)[0] == pytest.approx(0.6097, abs=1e-4)
    assert all(math.isnan(v) for v in wilson_interval(0, 0))


def test_the_paired_comparison_counts_discordant_pairs_and_tests_them_exactly():
    from adagrasp_drake.campaign.report import _paired, mcnemar

    def row(index, strategy, success):
        return SimpleNamespace(object="sphere_d72", error_range="small", trial_index=index,
                               strategy=strategy, success=success)

    rows = [row(i, "force_coordination", i < 2) for i in range(8)]
    rows += [row(i, "adaptive", i != 0) for i in range(8)]
    paired = _paired(rows, ["force_coordination", "adaptive"])["small"]
    assert (paired.pairs, paired.only_a, paired.only_b) == (8, 1, 6)
    # exact two-sided binomial: P(X <= 1 or X >= 6 | n = 7, 1/2) = 16 / 128
    assert paired.p_value == pytest.approx(0.125, abs=1e-12)
    assert mcnemar(0, 0) == 1.0


def test_the_report_gives_the_wall_time_from_the_first_start_to_the_last_end():
    from adagrasp_drake.campaign.report import _percent, span_hours, summarize

    def row(index, started, finished):
        return SimpleNamespace(object="sphere_d72", error_range="small", trial_index=index,
                               strategy="adaptive", success=False, failure_reason="dropped",
                               key=f"k{index}", status="error", started_at=started,
                               finished_at=finished)

    rows = [row(0, "2026-12-22T08:00:00.000+00:00", "2026-12-22T08:30:00.000+00:00"),
            row(1, "2026-12-22T07:45:00.000+00:00", "2026-12-22T07:50:00.000+00:00"),
            row(2, "2026-12-22T09:00:00.000+00:00", "2026-12-22T09:15:36.000+00:00")]
    summary = summarize(rows)
    assert summary.span == ("2026-12-22T07:45:00.000+00:00", "2026-12-22T09:15:36.000+00:00")
    assert span_hours(summary.span) == pytest.approx(1.51, abs=1e-9)
    # busy: 07:45-07:50, 08:00-08:30 and 09:00-09:15:36, the pauses between them left out
    assert summary.busy_hours == pytest.approx((5 + 30 + 15.6) / 60, abs=1e-9)
    assert _percent(summary.total()).startswith("0/3")


def test_the_report_counts_the_pushed_trials_whose_supervisor_still_held_the_object():
    from adagrasp_drake.campaign.report import markdown, summarize

    def row(index, strategy, reason, last_phase):
        return SimpleNamespace(
            object="sphere_d50", error_range="large", trial_index=index, strategy=strategy,
            success=reason is None, failure_reason=reason, key=f"{strategy}{index}",
            status="done", started_at="2026-12-22T08:00:00.000+00:00",
            finished_at="2026-12-22T08:00:20.000+00:00", sim_time_s=10.0, wall_time_s=20.0,
            result={"compensation": "arm", "estimates": [],
                    "phases": [{"name": "lift"}, {"name": last_phase}]})

    rows = [row(0, "adaptive", "pushed", "success"), row(1, "adaptive", "pushed", "failed"),
            row(2, "adaptive", None, "success"), row(3, "adaptive", "dropped", "failed"),
            row(0, "force_coordination", "pushed", "failed")]
    summary = summarize(rows)
    assert summary.pushed_held == {"adaptive": 1}
    text = markdown(summary)
    assert "| adaptive | dropped 1, pushed 2 | 1 |" in text
    assert "| force_coordination | pushed 1 | 0 |" in text


def test_busy_time_counts_overlapping_trials_once():
    from adagrasp_drake.campaign.report import busy_hours

    def at(minute):
        return f"2026-12-22T10:{minute:02d}:00.000+00:00"

    # two workers: [0, 20] and [10, 30] overlap, [25, 28] lies inside, [40, 45] after a pause
    intervals = [(at(10), at(30)), (at(0), at(20)), (at(40), at(45)), (at(25), at(28))]
    assert busy_hours(intervals) == pytest.approx(35 / 60, abs=1e-12)
    assert busy_hours([]) == 0.0


def test_planning_redraws_an_error_that_puts_the_object_inside_the_open_hand(tmp_path):
    from adagrasp_drake.campaign.plan import START_OVERLAP_M, draw_error
    from adagrasp_drake.grasp.maps import grasp_simulator
    from adagrasp_drake.objects.pose import PoseError

    path = tmp_path / "bands.yaml"
    path.write_text("objects: [cylinder_d60_h80]\nstrategies: [adaptive]\ntrials_per_cell: 20\n"
                    "seed: 2026\nranges:\n- {name: far, shift_min_mm: 20, shift_max_mm: 30}\n")
    config = load_campaign(path)
    simulator = grasp_simulator(objects.get("cylinder_d60_h80"), None)
    specs = plan_trials(config)
    assert sum(spec.redraws for spec in specs) > 0
    for spec in specs:
        e = spec.scenario.pose_error
        assert not simulator.start_overlap(PoseError.from_user(e.dx_mm, e.dy_mm, e.dtheta_deg),
                                           START_OVERLAP_M)
        for attempt in range(spec.redraws):  # every rejected draw did overlap
            r, _ = draw_error(config, spec.object, config.ranges[0], spec.index, attempt)
            assert simulator.start_overlap(PoseError.from_user(r.dx_mm, r.dy_mm, r.dtheta_deg),
                                           START_OVERLAP_M)
