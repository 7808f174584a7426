"""Golden trajectories: a trial's motion, small enough to commit, and the comparison with it.

A :class:`Trace` keeps, for one trial, the supervisor's phases (name, start, end) and, sampled at
:data:`SAMPLE_PERIOD` (20 Hz) *aligned on the phase changes* (in each phase at start + k·50 ms
up to its end, picked from the 10 ms log), the object's pose (position m, rotation vector rad),
each fingertip's world position (m, the plant's forward kinematics of the logged joint states),
each fingertip's normal force (N, the tactile sensor's) and each finger's state function; and
each finger's state-function switches from the 10 ms log. Aligning on the phases keeps a phase
that ends a little earlier from shifting every later sample.

:func:`compare` says where a new trace first leaves a golden one, beyond :data:`TOLERANCES`:
the phases must match name by name (their starts within ``phase_time``), the samples of each
phase agree up to the shorter of the two, and each finger's state function takes the same
values, switching within ``switch_time`` (discrete values switch at slightly different instants,
so they are not compared sample by sample). ``prefix=True`` accepts a new trace that covers only
the start of the golden one (a short run).

The golden files of the paper's four experiments, both strategies each, are ``tests/golden/``;
``python -m adagrasp_drake.sim.golden --write tests/golden`` makes them again (only for an intended
change of physics, controller, strategy or model: see the README, "Golden trajectories"), and
``--check tests/golden`` re-runs them and prints the largest difference per signal.

Each tolerance (:data:`TOLERANCES`) lies between what another CPU's rounding or a Drake patch
does and what a 10 % change of the physics does, measured over the 8 trials (README, "Golden
trajectories", with the commands): largest difference with NumPy and OpenBLAS on narrower SIMD
paths / with Drake 1.51.0 instead of 1.51.1 / with friction x0.9 (the smallest per trial):

* object position: 0.014 mm / none / 0.014-25 mm, tolerance 0.1 mm;
* object orientation: 0.46 mrad / none / 5.7-228 mrad, tolerance 3 mrad;
* fingertip position: 0.0058 mm / none / 0.049-4 mm, tolerance 0.05 mm;
* fingertip normal force: 0.0054 N / none / 0.044-9.9 N, tolerance 0.03 N;
* phase start and state-function switch: 0 / 0 / up to 2.5 s, tolerance 25 ms.

("none": below the files' float32 resolution.) One phase of one trial amplifies rounding far
beyond these (the block pushed in stick-slip by the impedance baseline) and carries wider
tolerances of its own, :data:`PHASE_TOLERANCES`. Finger stiffness x1.1 is seen in the 4 trials
where it acts (both ``sphere_arm`` ones, ``cylinder`` and ``block`` under ``impedance``: 0.1 to
9.9 N); under force coordination the stiffness acts only in a touch's admittance response, and
in the 4 other trials it moves nothing by more than 0.028 N and 2 µm: at most 5 times what
rounding does in the ``sphere_arm`` trials, too close for a tolerance with a margin on both
sides, so those 4 do not see it.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from adagrasp_drake.robot import hand

FORMAT = 1
"""Version of the golden file's layout."""
SAMPLE_PERIOD = 0.05
"""Sample period of a trace, s (20 Hz)."""
TRIALS = (("sphere_finger", "force_coordination"), ("sphere_finger", "adaptive"),
          ("sphere_arm", "force_coordination"), ("sphere_arm", "adaptive"),
          ("cylinder", "impedance"), ("cylinder", "adaptive"),
          ("block", "impedance"), ("block", "adaptive"))
"""The golden trials: (experiment of ``diagrams/grasp_{name}.yaml``, strategy)."""
REGENERATE = "python -m adagrasp_drake.sim.golden --write tests/golden"
"""The command that writes the golden files again."""

SAMPLED = {"object_position": (3,), "object_rotation": (3,), "tip_position": (5, 3),
           "normal_force": (5,), "state_function": (5,)}
"""The sampled signals and the shape of one sample (5: one per finger of ``hand.FINGERS``)."""
UNITS = {"object_position": "m", "object_rotation": "rad", "tip_position": "m",
         "normal_force": "N", "state_function": "", "phase_time": "s", "switch_time": "s"}

TOLERANCES = {
    "object_position": 1e-4,
    "object_rotation": 3e-3,
    "tip_position": 5e-5,
    "normal_force": 0.03,
    "phase_time": 0.025,
    "switch_time": 0.025,
}
"""Largest accepted difference per signal: the object's position and each fingertip's (m, the
distance), the object's orientation (rad, the angle between the two), each normal force (N),
a phase's start and a state-function switch (s, after aligning on the phase). Calibrated: see
the module docstring."""

PHASE_TOLERANCES = {
    ("block", "impedance"): {"pregrasp": {"object_position": 3e-4, "object_rotation": 0.012,
                                          "tip_position": 3e-4, "normal_force": 0.4}},
}
"""Wider tolerances of the sampled signals in one phase of one golden trial, where its dynamics
amplify rounding: (experiment, strategy) -> phase name -> signal -> tolerance.

In the block's impedance baseline the thumb and ring push the block in stick-slip over the table
(3.7-4.5 s of the pre-grasp), where a difference in the last bit grows by 1e8 in 0.2 s. On three
narrower floating-point paths of NumPy and OpenBLAS the trace left its file there by up to
0.086 mm (object), 4.0 mrad, 0.095 mm (tips) and 0.13 N, all of it within the pre-grasp; each
tolerance here is about three times that. In this phase its samples cannot tell rounding from a
10 % stiffness change (0.11 mm, 5.7 mrad, 0.14 mm, 0.27 N), which its phase starts show (0.12 s
late; rounding moves them by 0); friction x0.9 leaves it by 4 mm and 1.8 N elsewhere. README,
"Golden trajectories", gives the commands."""


def tolerances_for(experiment: str, strategy: str) -> dict:
    """The ``tolerances`` argument of :func:`compare` for one golden trial: its
    :data:`PHASE_TOLERANCES` under the key ``"phases"`` (nothing else differs from
    :data:`TOLERANCES`)."""
    return {"phases": PHASE_TOLERANCES.get((experiment, strategy), {})}


@dataclass
class Trace:
    """One trial's golden trajectory (see the module docstring); SI units.

    ``phases``: (name, start, end) in order; ``t``: sample times; ``phase_of``: each sample's
    index into ``phases``; ``signals``: name -> array (samples first, shapes :data:`SAMPLED`);
    ``switches``: per finger, (t, value) of its state function, the first at the log's start;
    ``meta``: where it came from (scenario file, strategy, manifest)."""

    phases: list[tuple[str, float, float]]
    t: np.ndarray
    phase_of: np.ndarray
    signals: dict[str, np.ndarray]
    switches: list[list[tuple[float, int]]]
    meta: dict = field(default_factory=dict)

    @property
    def end(self) -> float:
        return self.phases[-1][2]

    def phase_samples(self, j: int) -> np.ndarray:
        """Indices of the samples of phase ``j``."""
        return np.flatnonzero(self.phase_of == j)


class GoldenFileError(ValueError):
    """A golden file is missing or malformed (the message names it and the command to run)."""


# ---- making a trace -------------------------------------------------------------------------

def sample_times(phases) -> tuple[np.ndarray, np.ndarray]:
    """The sample times of ``phases`` ((name, start, end), s) and each one's phase index: in
    every phase start + k·SAMPLE_PERIOD before its end, at least its start."""
    times, owner = [], []
    for j, (_, start, end) in enumerate(phases):
        count = max(1, math.ceil((end - start) / SAMPLE_PERIOD - 1e-6))
        times.extend(start + SAMPLE_PERIOD * np.arange(count))
        owner.extend([j] * count)
    return np.array(times), np.array(owner, dtype=np.int16)


def rotation_vector(quaternion: np.ndarray) -> np.ndarray:
    """Rotation vectors (rad) of unit quaternions (w, x, y, z), one per row."""
    q = np.asarray(quaternion, dtype=float)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    q = np.where(q[:, :1] < 0.0, -q, q)
    s = np.linalg.norm(q[:, 1:], axis=1)
    angle = 2.0 * np.arctan2(s, q[:, 0])
    scale = np.where(s > 1e-12, angle / np.maximum(s, 1e-300), 2.0)
    return q[:, 1:] * scale[:, None]


def rotation_angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The angle (rad) between the rotations of rotation vectors ``a`` and ``b``, row by row."""
    return _angle_of(_quaternion(a), _quaternion(b))


def _quaternion(v: np.ndarray) -> np.ndarray:
    v = np.atleast_2d(np.asarray(v, dtype=float))
    angle = np.linalg.norm(v, axis=1)
    half = 0.5 * angle
    scale = np.where(angle > 1e-12, np.sin(half) / np.maximum(angle, 1e-300), 0.5)
    return np.column_stack([np.cos(half), v * scale[:, None]])


def _angle_of(qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
    """Angle of qa⁻¹·qb, from its vector part and scalar part (accurate for small angles)."""
    w = qa[:, 0] * qb[:, 0] + np.sum(qa[:, 1:] * qb[:, 1:], axis=1)
    v = (qa[:, :1] * qb[:, 1:] - qb[:, :1] * qa[:, 1:] - np.cross(qa[:, 1:], qb[:, 1:]))
    return 2.0 * np.arctan2(np.linalg.norm(v, axis=1), np.abs(w))


def make_trace(log, phases, plant, arm, hand_instance, meta: dict | None = None) -> Trace:
    """The trace of a finished trial: its ``log`` (:class:`~adagrasp_drake.sim.trial.TrialLog`),
    ``phases`` (the result's list of {name, start, end}) and the ``plant`` with its ``arm`` and
    ``hand_instance`` model instances for the fingertips' kinematics."""
    table = [(p["name"], float(p["start"]), float(p["end"])) for p in phases]
    t, owner = sample_times(table)
    rows = np.minimum(np.searchsorted(log.t, t - 1e-6), len(log.t) - 1)
    q_object = log["object_state"][rows, :7]
    context = plant.CreateDefaultContext()
    n_hand = plant.num_positions(hand_instance)
    frames = [plant.GetFrameByName(hand.FingerNames(f).tip_frame) for f in hand.FINGERS]
    tips = np.empty((len(rows), len(frames), 3))
    for k, row in enumerate(rows):
        plant.SetPositions(context, arm, log["arm_state"][row, :7])
        plant.SetPositions(context, hand_instance, log["hand_state"][row, :n_hand])
        for i, frame in enumerate(frames):
            tips[k, i] = frame.CalcPoseInWorld(context).translation()
    states = np.rint(log["state_function"]).astype(int)
    switches = []
    for i in range(len(hand.FINGERS)):
        changes = np.flatnonzero(np.diff(states[:, i])) + 1
        switches.append([(float(log.t[0]), int(states[0, i]))]
                        + [(float(log.t[k]), int(states[k, i])) for k in changes])
    signals = {"object_position": q_object[:, 4:7],
               "object_rotation": rotation_vector(q_object[:, :4]), "tip_position": tips,
               "normal_force": log["normal_force"][rows], "state_function": states[rows]}
    return Trace(table, t, owner, signals, switches, dict(meta or {}))


def trace_of(finished, meta: dict | None = None) -> Trace:
    """The trace of a :class:`~adagrasp_drake.sim.trial.FinishedTrial`."""
    scene = finished.grasp.scene
    return make_trace(finished.log, finished.result.phases, scene.plant, scene.arm, scene.hand,
                      meta)


# ---- files ----------------------------------------------------------------------------------

def file_name(experiment: str, strategy: str) -> str:
    return f"{experiment}-{strategy}.npz"


def save(trace: Trace, path: str | Path) -> None:
    """Write ``trace`` to ``path`` (compressed .npz; float32 samples, far finer than any
    tolerance; the phases, switches and meta as JSON)."""
    header = {"format": FORMAT, "sample_period": SAMPLE_PERIOD, "units": UNITS,
              "phases": [list(p) for p in trace.phases],
              "switches": [[list(s) for s in finger] for finger in trace.switches],
              "meta": trace.meta}
    arrays = {name: np.asarray(trace.signals[name],
                               dtype=np.int8 if name == "state_function" else np.float32)
              for name in SAMPLED}
    np.savez_compressed(path, header=np.array(json.dumps(header)), t=trace.t,
                        phase_of=trace.phase_of, **arrays)


def load(path: str | Path) -> Trace:
    """The trace in ``path``; GoldenFileError naming the file and the remedy if it is missing
    or malformed."""
    path = Path(path)
    remedy = f"make the golden files with `{REGENERATE}` (see the README, Golden trajectories)"
    if not path.is_file():
        raise GoldenFileError(f"golden file {path} is missing: {remedy}")
    try:
        with np.load(path, allow_pickle=False) as data:
            header = json.loads(str(data["header"]))
            if header.get("format") != FORMAT:
                raise ValueError(f"format {header.get('format')!r}, expected {FORMAT}")
            arrays = {name: np.asarray(data[name], dtype=float) for name in SAMPLED}
            t, owner = np.asarray(data["t"], dtype=float), np.asarray(data["phase_of"])
        phases = [(str(n), float(a), float(b)) for n, a, b in header["phases"]]
        switches = [[(float(a), int(v)) for a, v in finger] for finger in header["switches"]]
        _check_shapes(arrays, t, owner, phases, switches)
    except (OSError, ValueError, KeyError, TypeError, zipfile.BadZipFile) as error:
        raise GoldenFileError(f"golden file {path} is malformed ({error}): {remedy}") from None
    return Trace(phases, t, owner, arrays, switches, header.get("meta", {}))


def _check_shapes(arrays, t, owner, phases, switches) -> None:
    if t.ndim != 1 or owner.shape != t.shape or not phases:
        raise ValueError("sample times and phase indices disagree")
    for name, shape in SAMPLED.items():
        if arrays[name].shape != (len(t), *shape):
            raise ValueError(f"{name} has shape {arrays[name].shape}, expected "
                             f"{(len(t), *shape)}")
    if owner.min() < 0 or owner.max() >= len(phases) or len(switches) != len(hand.FINGERS):
        raise ValueError("phase indices or switches out of range")


# ---- comparison -----------------------------------------------------------------------------

@dataclass(frozen=True)
class Divergence:
    """Where a new trace first leaves the golden one: the ``signal`` (a key of
    :data:`TOLERANCES`, or ``phase`` for another phase, ``state_function`` for other values),
    the ``finger`` (per-finger signals), the golden ``phase`` (index ``phase_index``) and
    ``time`` (s, the golden trace's), the golden and the new value, the ``tolerance``."""

    signal: str
    finger: str | None
    phase: str
    phase_index: int
    time: float
    golden: object
    new: object
    tolerance: float | None = None
    note: str = ""

    def __str__(self) -> str:
        who = f" of the {self.finger} finger" if self.finger else ""
        unit = UNITS.get(self.signal, "")
        text = (f"{self.signal}{who} diverges first at t = {self.time:.3f} s (phase "
                f"{self.phase_index} {self.phase}): golden {_fmt(self.golden)}, new "
                f"{_fmt(self.new)}")
        if self.tolerance is not None:
            text += f", beyond the tolerance {self.tolerance:g} {unit}".rstrip()
        return text + (f" ({self.note})" if self.note else "")


def _fmt(value) -> str:
    if isinstance(value, np.ndarray):
        return np.array2string(value, precision=6)
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def _errors(golden: Trace, new: Trace, rows_g, rows_n) -> dict[str, np.ndarray]:
    """Per signal, the difference of each aligned sample (samples first; per finger second)."""
    g, n = golden.signals, new.signals
    return {
        "object_position": np.linalg.norm(g["object_position"][rows_g]
                                          - n["object_position"][rows_n], axis=-1),
        "object_rotation": rotation_angle(g["object_rotation"][rows_g],
                                          n["object_rotation"][rows_n]),
        "tip_position": np.linalg.norm(g["tip_position"][rows_g] - n["tip_position"][rows_n],
                                       axis=-1),
        "normal_force": np.abs(g["normal_force"][rows_g] - n["normal_force"][rows_n]),
    }


def _value(trace: Trace, signal: str, row: int, finger: int | None):
    """One sample of ``signal`` (of ``finger``, for the per-finger signals)."""
    value = trace.signals[signal][row]
    if finger is None:
        return value.copy()
    return value[finger].copy() if value.ndim == 2 else float(value[finger])


def _phase_at(trace: Trace, time: float) -> int:
    starts = [start for _, start, _ in trace.phases]
    return max(0, int(np.searchsorted(starts, time + 1e-9)) - 1)


def compare(golden: Trace, new: Trace, *, tolerances: dict | None = None,
            prefix: bool = False) -> Divergence | None:
    """None if ``new`` follows ``golden`` within ``tolerances`` (signal -> tolerance, overriding
    :data:`TOLERANCES`; under ``"phases"``, phase name -> signal -> tolerance for the sampled
    signals of the phases of that name, as :func:`tolerances_for` gives), else the earliest
    :class:`Divergence`. ``prefix``: ``new`` may stop before ``golden`` ends (its last phase is
    then compared up to where it stops)."""
    found = _divergences(golden, new, {**TOLERANCES, **(tolerances or {})}, prefix)
    return min(found, key=lambda d: d.time) if found else None


def _divergences(golden: Trace, new: Trace, tol: dict, prefix: bool) -> list[Divergence]:
    found: list[Divergence] = []
    aligned = _aligned_phases(golden, new, tol, prefix, found)
    for j in range(aligned):
        rows_g, rows_n = golden.phase_samples(j), new.phase_samples(j)
        m = min(len(rows_g), len(rows_n))
        rows_g, rows_n = rows_g[:m], rows_n[:m]
        phase_tol = {**tol, **tol.get("phases", {}).get(golden.phases[j][0], {})}
        for signal, error in _errors(golden, new, rows_g, rows_n).items():
            bad = np.argwhere(error > phase_tol[signal])
            if len(bad):
                k = int(bad[0][0])
                finger = int(bad[0][1]) if error.ndim == 2 else None
                found.append(Divergence(
                    signal, None if finger is None else hand.FINGERS[finger], golden.phases[j][0],
                    j, float(golden.t[rows_g[k]]), _value(golden, signal, rows_g[k], finger),
                    _value(new, signal, rows_n[k], finger), phase_tol[signal]))
    end = min(golden.end, new.end)
    for i in range(len(hand.FINGERS)):
        divergence = _switch_divergence(golden, new, i, end, tol["switch_time"], aligned)
        if divergence is not None:
            found.append(divergence)
    return found


def _aligned_phases(golden: Trace, new: Trace, tol: dict, prefix: bool,
                    found: list[Divergence]) -> int:
    """How many leading phases match by name; appends the phase divergences to ``found``."""
    pg, pn = golden.phases, new.phases
    for j in range(min(len(pg), len(pn))):
        if pg[j][0] != pn[j][0]:
            found.append(Divergence("phase", None, pg[j][0], j, min(pg[j][1], pn[j][1]),
                                    pg[j][0], pn[j][0]))
            return j
        if abs(pn[j][1] - pg[j][1]) > tol["phase_time"]:
            found.append(Divergence("phase_time", None, pg[j][0], j, min(pg[j][1], pn[j][1]),
                                    pg[j][1], pn[j][1], tol["phase_time"]))
    j = min(len(pg), len(pn))
    if len(pn) > len(pg) or (len(pn) < len(pg) and not prefix):
        longer = pn if len(pn) > len(pg) else pg
        found.append(Divergence("phase", None, pg[j][0] if j < len(pg) else "(after the end)",
                                j, longer[j][1], pg[j][0] if j < len(pg) else None,
                                pn[j][0] if j < len(pn) else None))
    elif prefix and len(pn) < len(pg) and pn[-1][2] > pg[j - 1][2] + tol["phase_time"]:
        # the new trace is still in a phase the golden one had left by then
        found.append(Divergence("phase", None, pg[j][0], j, pg[j - 1][2] + tol["phase_time"],
                                pg[j][0], pn[j - 1][0]))
    return j


def _aligned_time(golden: Trace, new: Trace, time: float, aligned: int) -> float:
    """A time of ``new`` carried onto the golden time axis through its phase's start."""
    j = min(_phase_at(new, time), aligned - 1)
    return time - new.phases[j][1] + golden.phases[j][1] if j >= 0 else time


def steady_switches(switches: list[tuple[float, int]], hold: float) -> list[tuple[float, int]]:
    """A finger's state-function switches without the values it held for less than ``hold``
    (s): a touch lost for one sample and found again, as a sphere rolling under the thumb makes
    every 0.16 s in the ``sphere_arm`` trials. Which of those blips happen hangs on the last bits
    of the contact force near its threshold, so they are not compared; a value held longer is."""
    kept: list[tuple[float, int]] = []
    for k, (t, v) in enumerate(switches):
        until = switches[k + 1][0] if k + 1 < len(switches) else math.inf
        if until - t >= hold and (not kept or kept[-1][1] != v):
            kept.append((t, v))
    return kept


def _switch_divergence(golden: Trace, new: Trace, i: int, end: float, tolerance: float,
                       aligned: int) -> Divergence | None:
    """The first difference of finger ``i``'s state-function switches before ``end``."""
    finger = hand.FINGERS[i]
    g = [(t, v) for t, v in steady_switches(golden.switches[i], tolerance) if t <= end]
    n = [(_aligned_time(golden, new, t, aligned), v)
         for t, v in steady_switches(new.switches[i], tolerance) if t <= end]

    def at(time, golden_value, new_value, note, tol=None, signal="state_function"):
        j = _phase_at(golden, time)
        return Divergence(signal, finger, golden.phases[j][0], j, float(time), golden_value,
                          new_value, tol, note)

    def switch(which, k):
        if k >= len(which):
            return "none"
        return f"to {which[k][1]} at {which[k][0]:.3f} s"

    for k in range(min(len(g), len(n))):
        (tg, vg), (tn, vn) = g[k], n[k]
        note = f"switch {k}: golden {switch(g, k)}, new {switch(n, k)} (new time aligned)"
        if vg != vn:
            return at(min(tg, tn), vg, vn, note)
        if k > 0 and abs(tn - tg) > tolerance:
            return at(min(tg, tn), tg, tn, note, tolerance, "switch_time")
    if len(g) != len(n):
        k = min(len(g), len(n))
        longer = g if len(g) > len(n) else n
        t_extra, v_extra = longer[k]
        if t_extra <= end - tolerance:  # not one the other trace may make just past its end
            last = (g if longer is n else n)[-1][1]
            note = f"switch {k}: golden {switch(g, k)}, new {switch(n, k)} (new time aligned)"
            return at(t_extra, v_extra if longer is g else last,
                      v_extra if longer is n else last, note)
    return None


def largest_differences(golden: Trace, new: Trace) -> dict[str, tuple[float, str | None, float]]:
    """Per signal of :data:`TOLERANCES`, the largest difference over the aligned phases (value,
    finger, golden time): what :func:`compare` holds against the tolerances. For the switch
    times, over the switches that match in value."""
    huge = {name: math.inf for name in TOLERANCES}
    found: list[Divergence] = []
    aligned = _aligned_phases(golden, new, huge, True, found)
    out = {name: (0.0, None, 0.0) for name in TOLERANCES}
    for j in range(aligned):
        dt = abs(new.phases[j][1] - golden.phases[j][1])
        if dt > out["phase_time"][0]:
            out["phase_time"] = (dt, None, golden.phases[j][1])
        rows_g, rows_n = golden.phase_samples(j), new.phase_samples(j)
        m = min(len(rows_g), len(rows_n))
        for signal, error in _errors(golden, new, rows_g[:m], rows_n[:m]).items():
            if error.size and error.max() > out[signal][0]:
                k, *f = np.unravel_index(int(np.argmax(error)), error.shape)
                out[signal] = (float(error.max()), hand.FINGERS[f[0]] if f else None,
                               float(golden.t[rows_g[k]]))
    end = min(golden.end, new.end)
    for i, finger in enumerate(hand.FINGERS):
        g = [(t, v) for t, v in golden.switches[i] if t <= end]
        n = [(_aligned_time(golden, new, t, aligned), v) for t, v in new.switches[i] if t <= end]
        for (tg, vg), (tn, vn) in list(zip(g, n))[1:]:
            if vg != vn:
                break
            if abs(tn - tg) > out["switch_time"][0]:
                out["switch_time"] = (abs(tn - tg), finger, tg)
    return out


# ---- running the golden trials ----------------------------------------------------------------

def scenario_for(experiment: str, strategy: str, scale: dict[str, float] | None = None):
    """The scenario of a golden trial, each dotted field of ``scale`` multiplied by its factor
    (e.g. ``{"controller.stiffness_n_m": 1.1}``; a mutation). Golden trials run with the ideal
    sensor: they pin the physics and the control; the noise has tests of its own."""
    from adagrasp_drake.paths import diagrams_dir
    from adagrasp_drake.sim.scenario import load_scenario

    scenario = load_scenario(diagrams_dir() / f"grasp_{experiment}.yaml")
    scenario.strategy = strategy
    scenario.tactile.ideal = True
    for dotted, factor in (scale or {}).items():
        section, _, name = dotted.partition(".")
        owner = getattr(scenario, section, None)
        value = getattr(owner, name, None) if owner is not None else None
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            raise ValueError(f"scale: {dotted!r} is not a numeric scenario field "
                             f"(e.g. controller.stiffness_n_m)")
        setattr(owner, name, type(value)(value * factor))
    return scenario.validate()


def golden_meta(experiment: str, strategy: str) -> dict:
    """What a golden file records of the run that made it."""
    from adagrasp_drake.manifest import run_manifest

    return {"experiment": experiment, "strategy": strategy,
            "scenario_file": f"diagrams/grasp_{experiment}.yaml", "manifest": run_manifest()}


def run(experiment: str, strategy: str, *, scale=None, until: float | None = None):
    """Simulate a golden trial (mutated by ``scale``, stopped at ``until`` s): (result, trace)."""
    from adagrasp_drake.sim.trial import simulate_trial

    finished = simulate_trial(scenario_for(experiment, strategy, scale), until=until)
    return finished.result, trace_of(finished, golden_meta(experiment, strategy))


def _parse_scale(items) -> dict[str, float]:
    """``["controller.stiffness_n_m=1.1", ...]`` -> ``{"controller.stiffness_n_m": 1.1}``."""
    out = {}
    for item in items or ():
        name, _, factor = item.partition("=")
        try:
            out[name] = float(factor)
        except ValueError:
            raise ValueError(f"--scale {item!r}: expected FIELD=FACTOR") from None
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m adagrasp_drake.sim.golden",
        description="Write the golden trajectories again, or re-run and compare with them.")
    what = parser.add_mutually_exclusive_group(required=True)
    what.add_argument("--write", metavar="DIR", help="simulate and write the golden files")
    what.add_argument("--check", metavar="DIR", help="simulate and compare with the golden files")
    parser.add_argument("--only", nargs="+", metavar="EXPERIMENT/STRATEGY",
                        help="these trials only (default: all of TRIALS)")
    parser.add_argument("--scale", nargs="+", metavar="FIELD=FACTOR",
                        help="with --check: multiply scenario fields (a mutation)")
    parser.add_argument("--json", metavar="FILE", help="with --check: write the figures here")
    parser.add_argument("--save", metavar="DIR", help="with --check: write the new traces here")
    args = parser.parse_args(argv)
    try:
        return _main(args)
    except ValueError as error:  # a missing or malformed golden file, a bad --only or --scale
        print(f"{parser.prog}: error: {error}", file=sys.stderr)
        return 2


def _main(args) -> int:
    trials = [tuple(item.split("/")) for item in args.only] if args.only else list(TRIALS)
    unknown = [("/".join(trial)) for trial in trials if trial not in TRIALS]
    if unknown:
        raise ValueError(f"--only {' '.join(unknown)}: not a golden trial (one of "
                         f"{', '.join('/'.join(t) for t in TRIALS)})")
    scale = _parse_scale(args.scale)
    figures, code = {}, 0
    for experiment, strategy in trials:
        folder = Path(args.write or args.check)
        path = folder / file_name(experiment, strategy)
        reference = None if args.write else load(path)
        result, trace = run(experiment, strategy, scale=scale if args.check else None)
        if args.write:
            folder.mkdir(parents=True, exist_ok=True)
            save(trace, path)
            print(f"{path}: {len(trace.t)} samples, {len(trace.phases)} phases, "
                  f"{path.stat().st_size / 1000:.1f} kB, success {result.success}")
            continue
        if args.save:
            Path(args.save).mkdir(parents=True, exist_ok=True)
            save(trace, Path(args.save) / file_name(experiment, strategy))
        largest = largest_differences(reference, trace)
        divergence = compare(reference, trace, tolerances=tolerances_for(experiment, strategy))
        code |= divergence is not None
        figures[f"{experiment}/{strategy}"] = {
            "largest": largest, "divergence": None if divergence is None else str(divergence)}
        print(f"{experiment}/{strategy}: {divergence or 'follows the golden trace'}")
        for name, (value, finger, time) in largest.items():
            print(f"  {name:16s} {value:.3g} {UNITS[name]} (tolerance {TOLERANCES[name]:g})"
                  + (f" {finger}" if finger else "") + f" at {time:.2f} s")
        for phase, wider in PHASE_TOLERANCES.get((experiment, strategy), {}).items():
            print(f"  (in {phase}: " + ", ".join(f"{name} {value:g}" for name, value
                                                 in wider.items()) + ")")
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=1))
    return int(code)


if __name__ == "__main__":
    sys.exit(main())
