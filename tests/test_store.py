"""The results store's record of what ran: per-trial scenarios, the campaign identity and its
refusals, run manifests, old stores; and the report's list of failed trials and runs."""

import json
import os
import sqlite3
from dataclasses import asdict
from pathlib import Path

import pytest

from adagrasp_drake import cli

from adagrasp_drake.sim import identity
from adagrasp_drake.campaign.plan import load_campaign, plan_trials
from adagrasp_drake.campaign.execution import make_row, run_campaign
from adagrasp_drake.manifest import run_manifest
from adagrasp_drake.campaign.replay import stored_trial
from adagrasp_drake.campaign.report import markdown, summarize
from adagrasp_drake.campaign.store import ResultsStore, StoreMismatch
from adagrasp_drake.sim.config_data import plain_data
from campaigns import write_campaign

TESTS = Path(__file__).resolve().parent
IDENTITY = {"campaign": "c", "rules": "r1", "plans": "p", "models": "m", "package": "0.1.0",
            "digest": "d1"}


def _row(spec, status="done", success=True, reason=None):
    result = {"success": success, "failure_reason": reason, "final_dq": -0.1, "sim_time_s": 1.0,
              "compensation": "none", "estimates": [], "true_error": {}}
    return make_row(spec, "hash", "2026-01-01T00:00:00.000+00:00", 1.0, status,
                    result if status == "done" else None, None if status == "done" else "x")


def _specs(tmp_path):
    config = load_campaign(write_campaign(tmp_path))
    return config, plan_trials(config)


def test_a_row_keeps_its_trials_whole_scenario(tmp_path):
    _, specs = _specs(tmp_path)
    with ResultsStore(tmp_path / "s.sqlite", config_hash="hash", create=True) as store:
        assert store.record(_row(specs[0]))
        (row,) = store.rows()
    assert row.scenario == plain_data(specs[0].scenario)
    assert row.scenario["pose_error"] == plain_data(specs[0].scenario.pose_error)


def test_runs_are_recorded_with_their_manifest_and_the_identity_is_kept(tmp_path):
    path = tmp_path / "s.sqlite"
    with ResultsStore(path, config_hash="hash", create=True) as store:
        assert store.identity is None and store.runs() == []
        store.begin_run(run_manifest(IDENTITY))
        store.begin_run(run_manifest(IDENTITY))
    with ResultsStore(path) as store:
        runs = store.runs()
        assert store.identity == IDENTITY
    assert len(runs) == 2 and all(r.note is None for r in runs)
    assert runs[0].manifest["identity"] == IDENTITY
    assert runs[0].manifest["drake"] == run_manifest()["drake"]
    assert runs[0].started_at <= runs[1].started_at


def test_a_store_run_under_another_identity_is_refused_saying_what_changed(tmp_path):
    _, specs = _specs(tmp_path)
    path = tmp_path / "s.sqlite"
    with ResultsStore(path, config_hash="hash", create=True) as store:
        store.begin_run(run_manifest(IDENTITY))
        store.record(_row(specs[0]))
    other = {**IDENTITY, "rules": "r2", "digest": "d2"}
    with ResultsStore(path, config_hash="hash", create=True) as store:
        with pytest.raises(StoreMismatch, match=r"changed: the compensation rules \(r1 -> r2\)"):
            store.begin_run(run_manifest(other))
        assert store.identity == IDENTITY and len(store.runs()) == 1  # nothing written
        run = store.begin_run(run_manifest(other), allow_identity_change=True)
        assert store.identity == other
    assert "--allow-identity-change" in run.note and "r1 -> r2" in run.note
    with ResultsStore(path) as store:
        assert store.runs()[-1].note == run.note


def test_a_store_from_before_identities_and_scenarios_opens_and_refuses_to_resume(tmp_path):
    path = tmp_path / "old.sqlite"
    columns = ("key TEXT PRIMARY KEY, config_hash TEXT NOT NULL, object TEXT NOT NULL, "
               "error_range TEXT NOT NULL, trial_index INTEGER NOT NULL, strategy TEXT NOT NULL, "
               "seed INTEGER NOT NULL, dx_mm REAL NOT NULL, dy_mm REAL NOT NULL, "
               "dtheta_deg REAL NOT NULL, status TEXT NOT NULL, success INTEGER NOT NULL, "
               "failure_reason TEXT, error TEXT, result_json TEXT, started_at TEXT NOT NULL, "
               "finished_at TEXT NOT NULL, wall_time_s REAL NOT NULL, sim_time_s REAL")
    with sqlite3.connect(path) as db:
        db.execute("CREATE TABLE campaign (name TEXT PRIMARY KEY, value TEXT NOT NULL)")
        db.execute(f"CREATE TABLE trials ({columns})")
        db.execute("INSERT INTO campaign VALUES ('config_hash', 'hash'), ('config', '')")
        db.execute("INSERT INTO trials VALUES ('a/small/0/adaptive', 'hash', 'sphere_d72', "
                   "'small', 0, 'adaptive', 1, 1.0, 2.0, 0.0, 'done', 1, NULL, NULL, "
                   "'{\"success\": true}', 't0', 't1', 3.0, 4.0)")
    with ResultsStore(path, config_hash="hash", create=True) as store:
        (row,) = store.rows()
        assert row.scenario is None and row.result == {"success": True}
        with pytest.raises(StoreMismatch, match="records no identity"):
            store.begin_run(run_manifest(IDENTITY))
        assert store.begin_run(run_manifest(IDENTITY), allow_identity_change=True).note


def test_a_campaign_refuses_a_store_whose_rules_changed_and_resumes_when_allowed(
        tmp_path, monkeypatch):
    monkeypatch.setenv("PYTHONPATH",
                       os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")]))
    config, specs = _specs(tmp_path)
    store = tmp_path / "s.sqlite"
    run = run_campaign(config, store, workers=2, progress=False, runner="campaign_runners:die")
    assert (run.planned, run.ran, run.unfinished) == (4, 4, 4)
    real_rule = identity.rule_for

    def stricter_rule(name, table=None):
        rule = real_rule(name, table)
        return type(rule)(**{**asdict(rule), "eps2_mm": rule.eps2_mm + 1.0})

    monkeypatch.setattr(identity, "rule_for", stricter_rule)
    with pytest.raises(StoreMismatch, match="changed: the compensation rules"):
        run_campaign(config, store, progress=False, runner="campaign_runners:die")
    assert cli.main(["campaign", str(tmp_path / "tiny.yaml"), "--store", str(store),
                     "--no-progress"]) == 2
    again = run_campaign(config, store, progress=False, runner="campaign_runners:die",
                         allow_identity_change=True)
    assert (again.already_stored, again.ran) == (4, 0)
    with ResultsStore(store) as s:
        runs = s.runs()
        assert s.identity == identity.campaign_identity(config)
    assert len(runs) == 2 and "the compensation rules" in runs[1].note


def test_a_stored_trial_drawn_with_another_error_is_refused_naming_its_key(tmp_path, monkeypatch):
    monkeypatch.setenv("PYTHONPATH",
                       os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")]))
    config, specs = _specs(tmp_path)
    store = tmp_path / "s.sqlite"
    run_campaign(config, store, workers=2, progress=False, runner="campaign_runners:die")
    key = specs[1].key
    with sqlite3.connect(store) as db:
        (text,) = db.execute("SELECT scenario_json FROM trials WHERE key = ?", (key,)).fetchone()
        scenario = json.loads(text)
        scenario["pose_error"]["dx_mm"] += 1.0
        db.execute("UPDATE trials SET scenario_json = ? WHERE key = ?",
                   (json.dumps(scenario), key))
    with pytest.raises(StoreMismatch, match=f"another scenario .* \\(first: {key}\\)"):
        run_campaign(config, store, progress=False, runner="campaign_runners:die")


def test_the_report_lists_failed_trials_with_their_replay_command_and_the_runs(tmp_path):
    _, specs = _specs(tmp_path)
    path = tmp_path / "s.sqlite"
    with ResultsStore(path, config_hash="hash", create=True) as store:
        store.begin_run(run_manifest(IDENTITY))
        for spec, (status, success, reason) in zip(specs, [("done", True, None),
                                                           ("done", False, "dropped"),
                                                           ("timeout", False, None)]):
            store.record(_row(spec, status, success, reason))
        rows, runs = store.rows(), store.runs()
    text = markdown(summarize(rows, runs=runs, store=str(path)))
    assert f"- {specs[1].key} (dropped): `adagrasp replay {path} {specs[1].key}`" in text
    assert f"- {specs[2].key} (timeout): `adagrasp replay {path} {specs[2].key}`" in text
    assert specs[0].key not in text.split("## Failed trials")[1].split("## Runs")[0]
    assert "identity d1 (campaign c, models m, package 0.1.0, plans p, rules r1)" in text
    out = tmp_path / "new" / "folder"
    assert cli.main(["report", str(path), "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["s.csv", "s.md", "s.png"]
    (tmp_path / "file").write_text("x")
    assert cli.main(["report", str(path), "--out", str(tmp_path / "file")]) == 2


def test_replay_refuses_an_unknown_key_and_a_trial_stored_without_its_scenario(tmp_path, capsys):
    _, specs = _specs(tmp_path)
    path = tmp_path / "s.sqlite"
    with ResultsStore(path, config_hash="hash", create=True) as store:
        store.record(_row(specs[0]))
    assert cli.main(["replay", str(path), "sphere_d72/small/9/adaptive"]) == 2
    assert "holds no trial 'sphere_d72/small/9/adaptive'" in capsys.readouterr().err
    with sqlite3.connect(path) as db:
        db.execute("UPDATE trials SET scenario_json = NULL")
    assert cli.main(["replay", str(path), specs[0].key]) == 2
    assert "stored before scenarios were kept" in capsys.readouterr().err
    assert cli.main(["replay", str(tmp_path / "none.sqlite"), specs[0].key]) == 2


def _older_layout(scenario: dict) -> dict:
    """``scenario`` as stores kept it before ``plant:`` was Drake's MultibodyPlantConfig."""
    older = {k: v for k, v in scenario.items() if k not in ("layout", "simulator")}
    older["plant"] = {"time_step": scenario["plant"]["time_step"],
                      "discrete_contact_approximation": "sap",
                      "contact_model": "hydroelastic_with_fallback", **scenario["layout"]}
    return older


def test_a_store_of_the_older_scenario_layout_resumes_and_replays(tmp_path, monkeypatch):
    monkeypatch.setenv("PYTHONPATH",
                       os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")]))
    config, specs = _specs(tmp_path)
    store = tmp_path / "s.sqlite"
    run_campaign(config, store, workers=2, progress=False, runner="campaign_runners:die")
    data = json.loads(config.to_json())
    data["scenario"] = _older_layout(data["scenario"])
    old_text = json.dumps(data, sort_keys=True, separators=(",", ":"))
    with sqlite3.connect(store) as db:
        db.execute("UPDATE campaign SET value = ? WHERE name = 'config'", (old_text,))
        db.execute("UPDATE campaign SET value = 'older' WHERE name = 'config_hash'")
        for key, text in db.execute("SELECT key, scenario_json FROM trials").fetchall():
            db.execute("UPDATE trials SET scenario_json = ? WHERE key = ?",
                       (json.dumps(_older_layout(json.loads(text))), key))
    again = run_campaign(config, store, progress=False, runner="campaign_runners:die")
    assert (again.already_stored, again.ran) == (4, 0)
    with ResultsStore(store) as s:
        assert (s.config_hash, s.config_text) == (config.digest(), config.to_json())
    row, scenario = stored_trial(store, specs[0].key)
    assert scenario == specs[0].scenario
    # another campaign in the older layout is still another campaign
    data["scenario"]["seed"] = 99
    with sqlite3.connect(store) as db:
        db.execute("UPDATE campaign SET value = ? WHERE name = 'config'",
                   (json.dumps(data, sort_keys=True, separators=(",", ":")),))
        db.execute("UPDATE campaign SET value = 'older' WHERE name = 'config_hash'")
    with pytest.raises(StoreMismatch, match="holds another campaign"):
        run_campaign(config, store, progress=False, runner="campaign_runners:die")
