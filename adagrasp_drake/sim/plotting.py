"""The paper-style figure of one grasp trial: each finger's fingertip, force and state over time.

:func:`write_trial_plot` draws a :class:`~adagrasp_drake.sim.trial.TrialLog` as three panels sharing
the time axis: the commanded fingertip's displacement from the start of the log (mm), the
tactile normal force (N) and the state function (missed, free, contact, grasp), one colour per
finger of :data:`adagrasp_drake.robot.hand.FINGERS`, with the supervisor's phases shaded and named.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from adagrasp_drake.control.finger_control import CONTACT, FREE, GRASP, MISSED
from adagrasp_drake.robot.hand import FINGERS
from adagrasp_drake.files import write_atomically
from adagrasp_drake.control.messages import Phase

if TYPE_CHECKING:
    from adagrasp_drake.sim.trial import TrialLog

SIGNAL_WIDTHS = {"phase": 1, "p_BC_commanded": 3 * len(FINGERS),
                 "normal_force": len(FINGERS), "state_function": len(FINGERS)}
"""The logged signals the figure needs and their widths."""
STATE_LABELS = {MISSED: "missed", FREE: "free", CONTACT: "contact", GRASP: "grasp"}
STATE_OFFSET = 0.05
"""Vertical spread of the fingers' state-function steps, so equal states stay visible."""


def _check_log(log: TrialLog) -> np.ndarray:
    """The log's times; ValueError naming an empty log or a missing or misshapen signal."""
    t = np.asarray(log.t, dtype=float).reshape(-1)
    if len(t) == 0:
        raise ValueError("trial log is empty: it has no samples")
    for name, width in SIGNAL_WIDTHS.items():
        if name not in log.signals:
            raise ValueError(f"trial log has no signal {name!r}; the plot needs "
                             f"{', '.join(SIGNAL_WIDTHS)}")
        shape = np.shape(log.signals[name])
        if shape != (len(t), width):
            raise ValueError(f"trial log signal {name!r} has shape {shape}, expected "
                             f"({len(t)}, {width}) (one row per sample)")
    phase = np.asarray(log["phase"][:, 0], dtype=float)
    last = len(Phase) - 1
    if not (np.all(np.isfinite(phase)) and phase.min() > -0.5 and phase.max() < last + 0.5):
        raise ValueError(f"trial log signal 'phase' must hold indices in [0, {last}] "
                         f"of the supervisor's phases, got values in "
                         f"[{phase.min()}, {phase.max()}]")
    return t


def _phase_spans(log: TrialLog, t: np.ndarray) -> list[tuple[str, float, float]]:
    """(name, start, end) of each run of one phase, s; the last run ends at the last sample."""
    names = log.phase_names()
    starts = [0] + [k for k in range(1, len(names)) if names[k] != names[k - 1]]
    ends = [t[k] for k in starts[1:]] + [t[-1]]
    return [(names[k], float(t[k]), float(end)) for k, end in zip(starts, ends)]


def _trial_figure(log: TrialLog, t: np.ndarray, title: str) -> bytes:
    """PNG bytes of the three panels (see the module docstring)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.transforms import blended_transform_factory

    n = len(FINGERS)
    p = np.asarray(log["p_BC_commanded"], dtype=float).reshape(len(t), n, 3)
    dp_mm = np.linalg.norm(p - p[0], axis=2) * 1000.0
    force = np.asarray(log["normal_force"], dtype=float)
    state = np.asarray(log["state_function"], dtype=float)

    fig, (tips, forces, states) = plt.subplots(3, 1, figsize=(7.2, 7.6), dpi=100, sharex=True,
                                               layout="constrained")
    for i, finger in enumerate(FINGERS):
        colour = f"C{i}"
        tips.plot(t, dp_mm[:, i], color=colour, lw=1.2, label=finger)
        forces.plot(t, force[:, i], color=colour, lw=1.2)
        states.step(t, state[:, i] + (i - (n - 1) / 2) * STATE_OFFSET, where="post",
                    color=colour, lw=1.2)
    tips.set_ylabel("|Δp| commanded (mm)")
    forces.set_ylabel("normal force (N)")
    states.set_ylabel("state function")
    states.set_yticks(list(STATE_LABELS), list(STATE_LABELS.values()))
    states.set_ylim(MISSED - 0.4, GRASP + 0.4)
    states.set_xlabel("time (s)")
    fig.legend(loc="outside lower center", ncol=n, fontsize=8, frameon=False)

    spans = _phase_spans(log, t)
    for k, (name, start, end) in enumerate(spans):
        for ax in (tips, forces, states):
            if k % 2:
                ax.axvspan(start, end, color="0.92", lw=0, zorder=0)
            if k:
                ax.axvline(start, color="0.5", lw=0.6, ls="--", zorder=1)
        top = blended_transform_factory(tips.transData, tips.transAxes)
        tips.text((start + end) / 2, 1.02, name, transform=top, rotation=60, fontsize=7,
                  ha="left", va="bottom", rotation_mode="anchor")
    for ax in (tips, forces, states):
        ax.set_xlim(t[0], t[-1] if t[-1] > t[0] else t[0] + 1e-3)
        ax.grid(alpha=0.3)
    if title:
        fig.suptitle(title, fontsize=10)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    plt.close(fig)
    return buffer.getvalue()


def write_trial_plot(log: TrialLog, path: str | Path, *, title: str = "") -> Path:
    """Write the figure of ``log`` (see the module docstring) as a PNG to ``path``; returns it.

    Time in s, fingertip displacement in mm, forces in N; the supervisor's phases are read from
    the ``phase`` signal. The file is written through a temporary file in the same folder, so
    nothing is created on error. Raises ``ValueError`` for an empty log, a missing or misshapen
    signal (``phase``, ``p_BC_commanded``, ``normal_force``, ``state_function``), phase values
    outside the phases' indices, or a folder that does not exist.
    """
    path = Path(path)
    if not path.parent.is_dir():
        raise ValueError(f"folder {str(path.parent)!r} of the trial plot does not exist")
    if path.is_dir():
        raise ValueError(f"trial plot path {str(path)!r} is a folder, expected a file name")
    t = _check_log(log)
    write_atomically({path: _trial_figure(log, t, title)})
    return path
