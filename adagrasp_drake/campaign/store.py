"""The campaign's results store: one SQLite file, one row per finished trial.

Each row is committed in its own transaction as its trial finishes (write-ahead log, full sync),
so a campaign killed at any moment, even by ``kill -9``, loses at most the trials still running,
and the trial key is the primary key, so no trial is ever stored twice. A row keeps the trial's
whole scenario (``adagrasp replay`` re-runs it) and its JSON result, whose manifest names the
code, libraries and machine that ran it.

The store keeps its campaign's configuration and identity (:mod:`adagrasp_drake.sim.identity`: the
configuration, the rules, plans and models of its objects, the package version) and one record
per run of the campaign, with that run's manifest. A store holds one campaign: another
configuration is refused; resuming under another identity (a rule, a plan or a model changed)
is refused with what changed, unless explicitly allowed, and the allowance is recorded.
"""

from __future__ import annotations

import json
import sqlite3
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable

STATUSES = ("done", "error", "timeout", "crashed")
"""``done``: the trial ran and was judged (successful or not); ``error``: it raised;
``timeout``: it passed the wall-clock limit and was stopped; ``crashed``: its process died."""

_SCHEMA = """
CREATE TABLE IF NOT EXISTS campaign (name TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS runs (
    started_at TEXT NOT NULL,
    manifest_json TEXT NOT NULL,
    note TEXT
);
CREATE TABLE IF NOT EXISTS trials (
    key TEXT PRIMARY KEY,
    config_hash TEXT NOT NULL,
    object TEXT NOT NULL,
    error_range TEXT NOT NULL,
    trial_index INTEGER NOT NULL,
    strategy TEXT NOT NULL,
    seed INTEGER NOT NULL,
    dx_mm REAL NOT NULL,
    dy_mm REAL NOT NULL,
    dtheta_deg REAL NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('done', 'error', 'timeout', 'crashed')),
    success INTEGER NOT NULL,
    failure_reason TEXT,
    error TEXT,
    result_json TEXT,
    started_at TEXT NOT NULL,
    finished_at TEXT NOT NULL,
    wall_time_s REAL NOT NULL,
    sim_time_s REAL,
    scenario_json TEXT
);
"""

COLUMNS = ("key", "config_hash", "object", "error_range", "trial_index", "strategy", "seed",
           "dx_mm", "dy_mm", "dtheta_deg", "status", "success", "failure_reason", "error",
           "result_json", "started_at", "finished_at", "wall_time_s", "sim_time_s",
           "scenario_json")


@dataclass(frozen=True)
class TrialRow:
    """One stored trial. ``result`` is the trial's JSON result (None unless ``done``); ``error``
    what went wrong otherwise; ``scenario`` the trial's whole scenario
    (``adagrasp_drake.sim.scenario.plain_data``; None in stores written before it was kept). Times
    are ISO 8601 UTC, durations s."""

    key: str
    config_hash: str
    object: str
    error_range: str
    trial_index: int
    strategy: str
    seed: int
    dx_mm: float
    dy_mm: float
    dtheta_deg: float
    status: str
    success: bool
    failure_reason: str | None
    error: str | None
    result: dict | None
    started_at: str
    finished_at: str
    wall_time_s: float
    sim_time_s: float | None
    scenario: dict | None = None

    def values(self) -> tuple:
        fields = {**self.__dict__, "success": int(self.success),
                  "result_json": _json_or_none(self.result),
                  "scenario_json": _json_or_none(self.scenario)}
        return tuple(fields[c] for c in COLUMNS)

    @classmethod
    def from_values(cls, values: tuple) -> TrialRow:
        data = dict(zip(COLUMNS, values))
        result, scenario = data.pop("result_json"), data.pop("scenario_json")
        return cls(**{**data, "success": bool(data["success"]),
                      "result": None if result is None else json.loads(result),
                      "scenario": None if scenario is None else json.loads(scenario)})


def _json_or_none(value) -> str | None:
    return None if value is None else json.dumps(value, sort_keys=True)


@dataclass(frozen=True)
class RunRecord:
    """One run of the campaign into the store: when, the manifest of the process that ran it
    (with the campaign identity), and a note (an allowed change of identity)."""

    started_at: str
    manifest: dict
    note: str | None


def utc_now() -> str:
    """Now, as ISO 8601 UTC to the millisecond (the store's time stamps)."""
    return datetime.now(timezone.utc).isoformat(timespec="milliseconds")


class StoreMismatch(ValueError):
    """The store holds another campaign, or is not a results store."""


class ResultsStore:
    """A campaign's SQLite store (see the module docstring)."""

    def __init__(self, path: str | Path, *, config_hash: str | None = None,
                 config_text: str | None = None, create: bool = False,
                 same_campaign: Callable[[str], bool] | None = None):
        """Open the store at ``path``. With ``create``, a missing file is made for the campaign
        ``config_hash``; an existing store must hold that same campaign. Without, the file must
        exist (to read a finished campaign). ``same_campaign(recorded config text)`` may say that
        a store recorded under another hash holds this campaign in an older layout of its
        configuration; the store then records today's hash and text in its place."""
        self.path = Path(path)
        if not create and not self.path.is_file():
            raise StoreMismatch(f"results store {str(self.path)!r} does not exist")
        try:
            self._db = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=FULL")
            self._db.executescript(_SCHEMA)
            columns = {row[1] for row in self._db.execute("PRAGMA table_info(trials)")}
            if "scenario_json" not in columns:  # a store from before scenarios were kept
                self._db.execute("ALTER TABLE trials ADD COLUMN scenario_json TEXT")
            stored = dict(self._db.execute("SELECT name, value FROM campaign"))
        except sqlite3.DatabaseError as error:
            raise StoreMismatch(f"{str(self.path)!r} is not a results store: {error}") from None
        if config_hash is not None:
            if not stored:
                with self._db:
                    self._db.execute("BEGIN")
                    self._db.executemany("INSERT INTO campaign VALUES (?, ?)",
                                         [("config_hash", config_hash),
                                          ("config", config_text or "")])
                stored = {"config_hash": config_hash, "config": config_text or ""}
            elif (stored.get("config_hash") != config_hash and same_campaign is not None
                  and stored.get("config") and same_campaign(stored["config"])):
                with self._db:
                    self._db.execute("BEGIN")
                    self._db.executemany("UPDATE campaign SET value = ? WHERE name = ?",
                                         [(config_hash, "config_hash"),
                                          (config_text or "", "config")])
                stored.update(config_hash=config_hash, config=config_text or "")
            elif stored.get("config_hash") != config_hash:
                self.close()
                raise StoreMismatch(
                    f"results store {str(self.path)!r} holds another campaign (config hash "
                    f"{stored.get('config_hash')}, this one {config_hash}); use a new store")
        self.config_hash = stored.get("config_hash")
        self.config_text = stored.get("config")

    @property
    def identity(self) -> dict | None:
        """The identity the campaign was last run under (None before its first run, or in a
        store written before identities were kept)."""
        text = dict(self._db.execute("SELECT name, value FROM campaign")).get("identity")
        return None if text is None else json.loads(text)

    def begin_run(self, manifest: dict, *, allow_identity_change: bool = False) -> RunRecord:
        """Record a run of the campaign by the process of ``manifest`` (which holds the
        campaign's ``identity``). A store whose trials were run under another identity is
        refused with what changed, unless ``allow_identity_change``: the new identity is then
        kept and the change noted in the run's record."""
        identity = manifest["identity"]
        stored = self.identity
        note = None
        if stored != identity and (stored is not None or self.keys()):
            from adagrasp_drake.sim.identity import changed

            what = ("the store records no identity (written by an older version)"
                    if stored is None else "changed: " + "; ".join(changed(stored, identity)))
            if not allow_identity_change:
                raise StoreMismatch(
                    f"results store {str(self.path)!r} was run under another identity ({what}); "
                    "its trials and new ones would not be comparable. Use a new store, or "
                    "resume anyway with --allow-identity-change (recorded in the store)")
            note = (f"resumed under identity {identity['digest']} with "
                    f"--allow-identity-change; {what}")
        run = RunRecord(utc_now(), manifest, note)
        with self._db:
            self._db.execute("BEGIN IMMEDIATE")
            self._db.execute("INSERT OR REPLACE INTO campaign VALUES ('identity', ?)",
                             (json.dumps(identity, sort_keys=True),))
            self._db.execute("INSERT INTO runs VALUES (?, ?, ?)",
                             (run.started_at, json.dumps(manifest, sort_keys=True), note))
        return run

    def runs(self) -> list[RunRecord]:
        """Every recorded run of the campaign, oldest first."""
        cursor = self._db.execute("SELECT started_at, manifest_json, note FROM runs "
                                  "ORDER BY rowid")
        return [RunRecord(t, json.loads(m), note) for t, m, note in cursor]

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> ResultsStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def keys(self) -> set[str]:
        """The keys of the stored trials."""
        return {k for (k,) in self._db.execute("SELECT key FROM trials")}

    def record(self, row: TrialRow) -> bool:
        """Commit ``row``; False (and nothing written) if its trial is already stored."""
        if row.status not in STATUSES:
            raise ValueError(f"status must be one of {', '.join(STATUSES)}, got {row.status!r}")
        try:
            with self._db:
                self._db.execute("BEGIN IMMEDIATE")
                self._db.execute(f"INSERT INTO trials ({', '.join(COLUMNS)}) VALUES "
                                 f"({', '.join('?' * len(COLUMNS))})", row.values())
        except sqlite3.IntegrityError:
            return False
        return True

    def forget(self, statuses: tuple[str, ...]) -> int:
        """Delete the trials of the given statuses (to run them again); how many were deleted."""
        with self._db:
            self._db.execute("BEGIN IMMEDIATE")
            cursor = self._db.execute(
                f"DELETE FROM trials WHERE status IN ({', '.join('?' * len(statuses))})",
                statuses)
        return cursor.rowcount

    def rows(self) -> list[TrialRow]:
        """Every stored trial, ordered by key."""
        cursor = self._db.execute(f"SELECT {', '.join(COLUMNS)} FROM trials ORDER BY key")
        return [TrialRow.from_values(values) for values in cursor]
