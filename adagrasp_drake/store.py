"""The campaign's results store: one SQLite file, one row per finished trial.

Each row is committed in its own transaction as its trial finishes (write-ahead log, full sync),
so a campaign killed at any moment, even by ``kill -9``, loses at most the trials still running,
and the trial key is the primary key, so no trial is ever stored twice. The store also keeps the
campaign's configuration and its hash: a store holds one campaign, and resuming it with another
configuration is refused.
"""

from __future__ import annotations

import json
import sqlite3
from dataclasses import dataclass
from pathlib import Path

STATUSES = ("done", "error", "timeout", "crashed")
"""``done``: the trial ran and was judged (successful or not); ``error``: it raised;
``timeout``: it passed the wall-clock limit and was stopped; ``crashed``: its process died."""

_SCHEMA = """
CREATE TABLE IF NOT EXISTS campaign (name TEXT PRIMARY KEY, value TEXT NOT NULL);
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
    sim_time_s REAL
);
"""

COLUMNS = ("key", "config_hash", "object", "error_range", "trial_index", "strategy", "seed",
           "dx_mm", "dy_mm", "dtheta_deg", "status", "success", "failure_reason", "error",
           "result_json", "started_at", "finished_at", "wall_time_s", "sim_time_s")


@dataclass(frozen=True)
class TrialRow:
    """One stored trial. ``result`` is the trial's JSON result (None unless ``done``);
    ``error`` what went wrong otherwise. Times are ISO 8601 UTC, durations s."""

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

    def values(self) -> tuple:
        fields = {**self.__dict__, "success": int(self.success),
                  "result_json": None if self.result is None else json.dumps(self.result)}
        return tuple(fields[c] for c in COLUMNS)

    @classmethod
    def from_values(cls, values: tuple) -> TrialRow:
        data = dict(zip(COLUMNS, values))
        text = data.pop("result_json")
        return cls(**{**data, "success": bool(data["success"]),
                      "result": None if text is None else json.loads(text)})


class StoreMismatch(ValueError):
    """The store holds another campaign, or is not a results store."""


class ResultsStore:
    """A campaign's SQLite store (see the module docstring)."""

    def __init__(self, path: str | Path, *, config_hash: str | None = None,
                 config_text: str | None = None, create: bool = False):
        """Open the store at ``path``. With ``create``, a missing file is made for the campaign
        ``config_hash``; an existing store must hold that same campaign. Without, the file must
        exist (to read a finished campaign)."""
        self.path = Path(path)
        if not create and not self.path.is_file():
            raise StoreMismatch(f"results store {str(self.path)!r} does not exist")
        try:
            self._db = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=FULL")
            self._db.executescript(_SCHEMA)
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
            elif stored.get("config_hash") != config_hash:
                self.close()
                raise StoreMismatch(
                    f"results store {str(self.path)!r} holds another campaign (config hash "
                    f"{stored.get('config_hash')}, this one {config_hash}); use a new store")
        self.config_hash = stored.get("config_hash")
        self.config_text = stored.get("config")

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
                self._db.execute(f"INSERT INTO trials VALUES ({', '.join('?' * len(COLUMNS))})",
                                 row.values())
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
