"""Re-running a stored campaign trial: its scenario from the store, and whether it reproduces.

Every trial a campaign stores keeps its whole scenario (object, true error, strategy, seed and
every option), so ``adagrasp replay STORE KEY`` rebuilds it exactly, simulates it again (with a
Meshcat view or replay file on request) and checks the outcome, the failure reason and the final
Q-distance against the stored result. The final dQ is stored rounded to 1e-6; the same code on
the same machine reproduces it exactly, another CPU may round a contact differently and move it.
"""

from __future__ import annotations

from pathlib import Path

from adagrasp_drake.sim.identity import changed
from adagrasp_drake.sim.scenario import Scenario, scenario_from_data
from adagrasp_drake.campaign.store import ResultsStore, TrialRow

DQ_DIGITS = 6
"""Decimals of the stored ``final_dq`` (:func:`adagrasp_drake.sim.trial.judge` rounds to them)."""


def stored_trial(store_path: str | Path, key: str) -> tuple[TrialRow, Scenario]:
    """The stored row of trial ``key`` and its scenario. Raises ValueError naming the store
    and the key when there is no such store or trial, or the store kept no scenario."""
    with ResultsStore(store_path) as store:
        rows = {row.key: row for row in store.rows()}
    row = rows.get(key)
    if row is None:
        near = sorted(k for k in rows if k.split("/")[0] == key.split("/")[0])[:5]
        raise ValueError(f"results store {str(store_path)!r} holds no trial {key!r}"
                         + (f"; e.g. {', '.join(near)}" if near else
                            f" ({len(rows)} trials stored)"))
    if row.scenario is None:
        raise ValueError(f"trial {key!r} was stored before scenarios were kept; it cannot be "
                         "replayed from the store")
    return row, scenario_from_data(row.scenario)


def reproduces(row: TrialRow, result: dict) -> list[str]:
    """What differs between the stored trial and a new run's JSON ``result``: success, failure
    reason and final dQ (at the stored precision). Empty if it reproduced."""
    if row.status != "done":
        return [f"stored status {row.status} ({row.error}), now it finished: "
                f"{'success' if result['success'] else result['failure_reason']}"]
    stored = row.result
    differences = [f"{name}: stored {stored[name]!r}, now {result[name]!r}"
                   for name in ("success", "failure_reason") if stored[name] != result[name]]
    old, new = stored["final_dq"], result["final_dq"]
    if (old is None) != (new is None) or (
            old is not None and round(old, DQ_DIGITS) != round(new, DQ_DIGITS)):
        differences.append(f"final_dq: stored {old!r}, now {new!r}")
    return differences


def identity_changes(row: TrialRow, result: dict) -> list[str]:
    """What shaped the stored trial differently from the new run (code, rules, plans, models),
    from the identities in their manifests; empty if they agree or the store kept none."""
    before = ((row.result or {}).get("manifest") or {}).get("identity")
    after = (result.get("manifest") or {}).get("identity")
    return [] if before is None or after is None else changed(before, after)
