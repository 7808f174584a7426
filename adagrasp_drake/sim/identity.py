"""What shapes a trial's outcome besides its code: a hash per ingredient, and one over them all.

A trial is fixed by its scenario (object, true pose error, strategy, seed, gains, noise,
timing), the object's compensation rule (``diagrams/compensation.yaml``), its planned grasp
(``diagrams/planned_grasps.yaml``), the model files (object, hand, arm, table) and the package
version. :func:`scenario_identity` hashes each; :func:`campaign_identity` does the same for a
campaign (its configuration, the rules, plans and models of all its objects). Two results may
be pooled only if their identities agree; a results store refuses to resume under another one
and says which ingredient changed (:func:`changed`).

The hashes are SHA-256 of canonical JSON (sorted keys, shortest float repr) or of file bytes,
cut to 16 hex digits. The plans and rules are read from the shipped files, so every machine
hashes the same bits.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict

import adagrasp_drake
from adagrasp_drake import objects
from adagrasp_drake.grasp.compensation import rule_for, shipped_table
from adagrasp_drake.paths import models_dir
from adagrasp_drake.sim.config_data import plain_data
from adagrasp_drake.grasp.planning import plan_to_data, planned_grasp

ROBOT_MODELS = ("arm", "hand", "table")
"""The folders of ``models/`` every trial loads besides its object."""


def digest(data) -> str:
    """16 hex digits of SHA-256 over ``data`` as canonical JSON (or over ``bytes`` as given)."""
    raw = data if isinstance(data, bytes) else json.dumps(
        data, sort_keys=True, separators=(",", ":"), allow_nan=False).encode()
    return hashlib.sha256(raw).hexdigest()[:16]


def _tree_digest(folder) -> str:
    """A hash of every file's relative path and bytes below ``folder``."""
    files = sorted(p for p in folder.rglob("*") if p.is_file())
    return digest({str(p.relative_to(folder)): digest(p.read_bytes()) for p in files})


def model_digest(name: str) -> str:
    """A hash of the model files of object ``name`` (its SDF and mesh text where the catalog has
    no file: objects built on the fly) and of the robot and table models."""
    obj = objects.get(name)
    folder = models_dir() / "objects"
    files = sorted(folder.glob(f"{name}.*"))
    own = ({p.name: digest(p.read_bytes()) for p in files} if files
           else {"sdf": digest(objects.sdf_text(obj).encode()),
                 "obj": digest((objects.mesh_text(obj) or "").encode())})
    return digest({"object": own, **{m: _tree_digest(models_dir() / m) for m in ROBOT_MODELS}})


def rule_digest(name: str) -> str:
    """A hash of object ``name``'s compensation rule and of the table's shared settings."""
    table = asdict(shipped_table())
    table.pop("failures")
    table["objects"] = [asdict(rule_for(name))]
    return digest(table)


def plan_digest(name: str, plan=None) -> str:
    """A hash of ``plan``, by default object ``name``'s planned grasp."""
    return digest(plan_to_data(plan if plan is not None else planned_grasp(name)))


def _with_digest(parts: dict) -> dict:
    return {**parts, "digest": digest(parts)}


def scenario_identity(scenario, plan=None) -> dict:
    """The identity of a trial: hashes of its scenario, rule, plan (``plan``, the one the trial
    used, by default the object's planned grasp) and models, the package version, and
    ``digest`` over them."""
    name = scenario.object
    return _with_digest({"scenario": digest(plain_data(scenario)), "rule": rule_digest(name),
                         "plan": plan_digest(name, plan), "models": model_digest(name),
                         "package": adagrasp_drake.__version__})


def campaign_identity(config) -> dict:
    """The identity of a campaign: hashes of its configuration and of the rules, plans and
    models of its objects, the package version, and ``digest`` over them."""
    names = list(config.objects)
    return _with_digest({"campaign": config.digest(),
                         "rules": digest({n: rule_digest(n) for n in names}),
                         "plans": digest({n: plan_digest(n) for n in names}),
                         "models": digest({n: model_digest(n) for n in names}),
                         "package": adagrasp_drake.__version__})


INGREDIENTS = {"campaign": "the campaign configuration", "scenario": "the scenario",
               "rules": "the compensation rules", "rule": "the compensation rule",
               "plans": "the planned grasps", "plan": "the planned grasp",
               "models": "the model files", "package": "the package version"}


def changed(stored: dict, current: dict) -> list[str]:
    """The ingredients whose hashes differ between two identities, in words."""
    return [f"{INGREDIENTS.get(k, k)} ({stored.get(k)} -> {current.get(k)})"
            for k in sorted(set(stored) | set(current))
            if k != "digest" and stored.get(k) != current.get(k)]
