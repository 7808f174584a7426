"""Grasp-quality maps over the object's pose error, their figures and files.

A map (the paper's Figures 6, 7 and 9) covers a grid of object shifts ``(Δx, Δy)``: square
centres every ``step_m`` over ``[-range_m, range_m]²`` (17 x 17 = 289 squares by default) at one
angle error ``Δθ``. Each square holds the :mod:`adagrasp_drake.grasp.kinematic_grasp` grasp of the
planned grasp with the object off by that error: *direct* (the fingers follow their planned
lines) or *compensated* (finger targets replanned with the estimate equal to the true error, so
the map shows what finger compensation can do with a perfect estimate). Regions: ``reg_out``
(palm or fingertip start interferes), ``reg_grasp``, ``reg_fc`` (every finger with a target
touches and ``dQ < 0``). For non-rotating bodies :func:`angle_sweep` repeats both maps over ``Δθ``
(Figures 10-11).

The compensation thresholds are read off these maps by :mod:`adagrasp_drake.grasp.thresholds`.
``adagrasp map --object NAME --out DIR`` writes the figures and numbers of one object
(:func:`write_maps`).

Lengths are m and angles rad inside; the files and figures use mm and degrees, in fields named
``_mm`` and ``_deg``.
"""


import csv
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from adagrasp_drake.files import write_atomically
from adagrasp_drake.grasp.kinematic_grasp import OVERTRAVEL, GraspSimulator
from adagrasp_drake.objects import ObjectModel
from adagrasp_drake.grasp.planning import GraspPlan, planned_grasp
from adagrasp_drake.objects.pose import MAX_SHIFT, PoseError

MODES = ("direct", "compensated")
"""The two kinds of map: the planned grasp as it is, and with finger compensation."""

RANGE = 0.040
STEP = 0.005
"""Default half-width of a map and spacing of its squares, m (the paper's 5 mm squares)."""
MAX_SQUARES_PER_SIDE = 101
"""Largest number of squares along one side of a map (``2 range / step + 1``)."""
THETA_STEP_DEG = 5.0
"""Default angle step of :func:`angle_sweep`, degrees (the paper's)."""

CSV_COLUMNS = ("dx_mm", "dy_mm", "dtheta_deg", "mode", "region", "dq")


def check_grid(range_m, step_m) -> tuple[float, float]:
    """Validated ``range_m``, ``step_m`` (m); ValueError naming the field and the allowed range."""
    for name, value in (("range_m", range_m), ("step_m", step_m)):
        if (isinstance(value, bool) or not isinstance(value, (int, float))
                or not math.isfinite(value)):
            raise ValueError(f"{name} must be a finite number, got {value!r}")
    if not 0.0 < range_m <= MAX_SHIFT + 1e-12:
        raise ValueError(f"range_m = {range_m!r} must lie in (0, {MAX_SHIFT}] m (the workspace)")
    if not step_m > 0.0:
        raise ValueError(f"step_m = {step_m!r} must be > 0 m")
    per_side = 2 * int(math.floor(range_m / step_m + 1e-9)) + 1
    if per_side > MAX_SQUARES_PER_SIDE:
        raise ValueError(f"step_m = {step_m!r} gives {per_side} squares per side for range_m = "
                         f"{range_m!r}; at most {MAX_SQUARES_PER_SIDE} are allowed")
    return float(range_m), float(step_m)


def _offsets(range_m: float, step_m: float) -> np.ndarray:
    """Square centres along one axis: ``k step`` for ``|k step| <= range``, m."""
    n = int(math.floor(range_m / step_m + 1e-9))
    return np.arange(-n, n + 1) * step_m


def to_mm(x_m: float) -> float:
    """m -> mm, rounded to 1 nm so that grid values print as typed (5.0, not 5.000000000000001)."""
    return round(float(x_m) * 1000.0, 6)


def _deg(x_rad: float) -> float:
    """rad -> degrees, rounded to 1e-6 degrees for the same reason."""
    return round(math.degrees(float(x_rad)), 6)


@dataclass(frozen=True, eq=False)
class QualityMap:
    """One grasp-quality map of ``object_name`` (see the module docstring).

    ``dx``, ``dy`` (m) are the square centres, row-major with ``dy`` fastest; ``dq`` the
    Q-distance of each square's grasp (``inf`` when fewer than two fingers touch) and ``regions``
    its region ("out", "grasp" or "fc"). ``offsets`` are the centres along one axis (m), ``dtheta``
    the map's angle error (rad), ``mode`` one of :data:`MODES`.
    """

    object_name: str
    mode: str
    dtheta: float
    offsets: np.ndarray
    dx: np.ndarray
    dy: np.ndarray
    dq: np.ndarray
    regions: tuple[str, ...]

    @property
    def squares(self) -> int:
        return len(self.regions)

    def count(self, region: str) -> int:
        """How many squares are in ``region``."""
        return sum(r == region for r in self.regions)

    @property
    def reg_fc(self) -> int:
        """The number of force-closure squares (the paper's count)."""
        return self.count("fc")

    @property
    def fc_mask(self) -> np.ndarray:
        return np.array([r == "fc" for r in self.regions])

    @property
    def mean_dq(self) -> float:
        """Mean dQ over the squares with a grasp (regions "grasp" and "fc") where at least two
        fingers touched (finite dQ); NaN if there are none."""
        mask = np.array([r != "out" for r in self.regions]) & np.isfinite(self.dq)
        return float(np.mean(self.dq[mask])) if mask.any() else math.nan

    @property
    def hull(self):
        """``scipy.spatial.ConvexHull`` of the reg_fc square centres (m), or None when they are
        fewer than three or collinear."""
        from scipy.spatial import ConvexHull, QhullError

        points = np.column_stack([self.dx, self.dy])[self.fc_mask]
        if len(points) < 3:
            return None
        try:
            return ConvexHull(points)
        except QhullError:
            return None

    def summary(self) -> dict:
        """The map's counts, mean dQ and reg_fc hull area, in mm and degrees (JSON-ready)."""
        hull = self.hull
        mean = self.mean_dq
        return {
            "mode": self.mode,
            "dtheta_deg": _deg(self.dtheta),
            "squares": self.squares,
            "reg_fc": self.reg_fc,
            "reg_grasp": self.count("grasp"),
            "reg_out": self.count("out"),
            "mean_dq": None if math.isnan(mean) else mean,
            "fc_hull_area_mm2": None if hull is None else float(hull.volume * 1e6),
        }

    def rows(self) -> list[dict]:
        """One dict per square with the :data:`CSV_COLUMNS` (dq None when not finite)."""
        dtheta_deg = _deg(self.dtheta)
        return [{"dx_mm": to_mm(x), "dy_mm": to_mm(y), "dtheta_deg": dtheta_deg, "mode": self.mode,
                 "region": region, "dq": float(dq) if math.isfinite(dq) else None}
                for x, y, dq, region in zip(self.dx, self.dy, self.dq, self.regions)]


def grasp_simulator(obj: ObjectModel, plan: GraspPlan | None) -> GraspSimulator:
    """The kinematic grasp simulator of ``plan`` (default: the planned grasp) on ``obj``, as the
    maps run it."""
    return GraspSimulator(obj, planned_grasp(obj.name) if plan is None else plan,
                          overtravel=OVERTRAVEL)


def simulated_map(simulator: GraspSimulator, range_m: float, step_m: float, dtheta: float,
                  mode: str) -> QualityMap:
    """The ``mode`` map of ``simulator`` on a validated grid at angle error ``dtheta`` (rad)."""
    offsets = _offsets(range_m, step_m)
    dx, dy = (a.ravel() for a in np.meshgrid(offsets, offsets, indexing="ij"))
    errors = [PoseError(float(x), float(y), dtheta) for x, y in zip(dx, dy)]
    grasps = simulator.simulate_many(errors, errors if mode == "compensated" else None)
    return QualityMap(simulator.obj.name, mode, dtheta, offsets, dx, dy,
                      np.array([g.dq for g in grasps]), tuple(g.region for g in grasps))


def _check_dtheta(obj: ObjectModel, dtheta) -> float:
    if (isinstance(dtheta, bool) or not isinstance(dtheta, (int, float))
            or not math.isfinite(dtheta)):
        raise ValueError(f"dtheta must be a finite number (rad), got {dtheta!r}")
    PoseError(0.0, 0.0, float(dtheta)).validate(obj)
    return float(dtheta)


def quality_map(obj: ObjectModel, plan: GraspPlan | None = None, *, range_m: float = RANGE,
                step_m: float = STEP, dtheta: float = 0.0, compensated: bool = False) -> QualityMap:
    """The grasp-quality map of ``plan`` (default: ``planned_grasp(obj.name)``) on ``obj``.

    Squares every ``step_m`` over ``[-range_m, range_m]²`` (m) at angle error ``dtheta`` (rad); the
    direct grasp, or with ``compensated`` the finger-compensated grasp with a perfect estimate.
    Raises ``ValueError`` naming the field for a range outside (0, 50 mm], a non-positive step,
    more than :data:`MAX_SQUARES_PER_SIDE` squares per side, an angle outside the object's range
    (rotating bodies take none), or an object without a plan.
    """
    range_m, step_m = check_grid(range_m, step_m)
    dtheta = _check_dtheta(obj, dtheta)
    return simulated_map(grasp_simulator(obj, plan), range_m, step_m, dtheta,
                         "compensated" if compensated else "direct")


@dataclass(frozen=True, eq=False)
class AngleSweep:
    """Direct and compensated maps of a non-rotating object for each ``dtheta_deg`` (degrees)."""

    object_name: str
    dtheta_deg: np.ndarray
    direct: tuple[QualityMap, ...]
    compensated: tuple[QualityMap, ...]

    def counts(self, mode: str) -> np.ndarray:
        """reg_fc count of each angle's ``mode`` map."""
        return np.array([m.reg_fc for m in getattr(self, mode)])

    def mean_dq(self, mode: str) -> np.ndarray:
        """Mean dQ of each angle's ``mode`` map (NaN where no square has a grasp)."""
        return np.array([m.mean_dq for m in getattr(self, mode)])


def _angles_deg(obj: ObjectModel, step_deg: float) -> np.ndarray:
    limit = math.degrees(obj.max_dtheta)
    n = int(math.floor(limit / step_deg + 1e-9))
    return np.round(np.arange(-n, n + 1) * step_deg, 9)


def check_angle_step(name: str, step_deg) -> float:
    """Validated angle step (degrees); ValueError naming ``name`` outside (0, 90]."""
    if (isinstance(step_deg, bool) or not isinstance(step_deg, (int, float))
            or not math.isfinite(step_deg) or not 0.0 < step_deg <= 90.0):
        raise ValueError(f"{name} must be a finite number in (0, 90] degrees, got {step_deg!r}")
    return float(step_deg)


def angle_sweep(obj: ObjectModel, plan: GraspPlan | None = None, *,
                step_deg: float = THETA_STEP_DEG, range_m: float = RANGE,
                step_m: float = STEP) -> AngleSweep:
    """Direct and compensated maps of a non-rotating ``obj`` for Δθ every ``step_deg`` degrees
    over ``[-max_dtheta, max_dtheta]`` (0 included). Raises ``ValueError`` for a rotating body,
    a step outside (0, 90] degrees or a bad grid (as :func:`quality_map`)."""
    if obj.rotating:
        raise ValueError(f"{obj.name} is a rotating body: its maps take no angle error")
    step_deg = check_angle_step("step_deg", step_deg)
    range_m, step_m = check_grid(range_m, step_m)
    simulator = grasp_simulator(obj, plan)
    angles = _angles_deg(obj, step_deg)
    maps = {mode: tuple(simulated_map(simulator, range_m, step_m, math.radians(a), mode)
                        for a in angles)
            for mode in MODES}
    return AngleSweep(obj.name, angles, maps["direct"], maps["compensated"])


# --- figures and files ----------------------------------------------------------------------


def _map_figure(quality: QualityMap, step_m: float) -> bytes:
    """PNG bytes of one heat map: dQ colours, reg_out grey, no-grasp white, reg_fc hull dashed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap, TwoSlopeNorm
    from matplotlib.patches import Patch

    n = len(quality.offsets)
    dq = quality.dq.reshape(n, n)
    out = np.array([r == "out" for r in quality.regions]).reshape(n, n)
    finite = np.isfinite(dq) & ~out
    edges_mm = (np.append(quality.offsets, quality.offsets[-1] + step_m) - step_m / 2) * 1000.0
    fig, ax = plt.subplots(figsize=(6.4, 5.4), dpi=100)
    ax.set_facecolor("white")
    if finite.any():
        values = dq[finite]
        low, high = float(values.min()), float(values.max())
        low, high = min(low, -1e-6), max(high, 1e-6)
        norm = TwoSlopeNorm(vmin=low, vcenter=0.0, vmax=high)
        mesh = ax.pcolormesh(edges_mm, edges_mm, np.ma.masked_where(~finite, dq).T,
                             cmap="RdYlGn_r", norm=norm, shading="flat")
        fig.colorbar(mesh, ax=ax, label="dQ (< 0: force closure)")
    if out.any():
        ax.pcolormesh(edges_mm, edges_mm, np.ma.masked_where(~out, out.astype(float)).T,
                      cmap=ListedColormap(["0.6"]), shading="flat")
    fc = quality.fc_mask
    ax.plot(quality.dx[fc] * 1000.0, quality.dy[fc] * 1000.0, "k.", markersize=3)
    hull = quality.hull
    if hull is not None:
        loop = np.append(hull.vertices, hull.vertices[0])
        ax.plot(hull.points[loop, 0] * 1000.0, hull.points[loop, 1] * 1000.0, "k--", lw=1.5)
    ax.set_xlabel("Δx (mm)")
    ax.set_ylabel("Δy (mm)")
    ax.set_aspect("equal")
    mean = quality.mean_dq
    ax.set_title(f"{quality.object_name}, {quality.mode}, Δθ = {math.degrees(quality.dtheta):g}°\n"
                 f"reg_fc {quality.reg_fc} of {quality.squares} squares, mean dQ "
                 + ("n/a" if math.isnan(mean) else f"{mean:.4f}"), fontsize=10)
    ax.legend(handles=[Patch(color="0.6", label="reg_out"),
                       Patch(facecolor="white", edgecolor="0.3", label="< 2 contacts"),
                       Patch(facecolor="none", edgecolor="k", ls="--", label="reg_fc hull")],
              loc="upper right", fontsize=7, framealpha=0.8)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    plt.close(fig)
    return buffer.getvalue()


def _sweep_figure(sweep: AngleSweep) -> bytes:
    """PNG bytes of reg_fc count and mean dQ against Δθ, direct and compensated."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(6.4, 6.0), dpi=100, sharex=True)
    for mode, style in zip(MODES, ("o-", "s--")):
        top.plot(sweep.dtheta_deg, sweep.counts(mode), style, label=mode, markersize=4)
        bottom.plot(sweep.dtheta_deg, sweep.mean_dq(mode), style, label=mode, markersize=4)
    top.set_ylabel("reg_fc squares")
    bottom.set_ylabel("mean dQ")
    bottom.set_xlabel("Δθ (deg)")
    top.legend(fontsize=8)
    top.grid(alpha=0.3)
    bottom.grid(alpha=0.3)
    top.set_title(f"{sweep.object_name}: force-closure region against the angle error", fontsize=10)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    plt.close(fig)
    return buffer.getvalue()


def _csv_text(rows: list[dict]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    for row in rows:
        writer.writerow(["" if row[c] is None else repr(float(row[c]))
                         if isinstance(row[c], float) else row[c] for c in CSV_COLUMNS])
    return buffer.getvalue()


def write_maps(obj: ObjectModel, out_dir: str | Path, plan: GraspPlan | None = None, *,
               range_m: float = RANGE, step_m: float = STEP,
               theta_step_deg: float = THETA_STEP_DEG) -> tuple[Path, ...]:
    """Compute and write the maps of ``obj``; returns the written paths.

    Files in ``out_dir`` (created if missing): ``NAME_direct.png`` and ``NAME_compensated.png``
    (heat maps at Δθ = 0), for non-rotating bodies ``NAME_angle_sweep.png`` (reg_fc count and mean
    dQ against Δθ, every ``theta_step_deg`` degrees), ``NAME_maps.csv`` (one row per square of
    every map: :data:`CSV_COLUMNS`, dq empty when fewer than two fingers touched) and
    ``NAME_maps.json`` (the same rows, dq null there, plus each map's summary and the plan). Numbers
    are written as Python's shortest round-trip ``repr`` in both, so they parse to equal floats.
    Everything is computed before the first file is created. Raises ``ValueError`` as
    :func:`quality_map` and :func:`angle_sweep`, or when ``out_dir`` exists and is not a folder.
    """
    range_m, step_m = check_grid(range_m, step_m)
    theta_step_deg = check_angle_step("theta_step_deg", theta_step_deg)
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise ValueError(f"out_dir {str(out_dir)!r} exists and is not a folder")
    plan = planned_grasp(obj.name) if plan is None else plan
    if obj.rotating:
        maps = [quality_map(obj, plan, range_m=range_m, step_m=step_m, compensated=c)
                for c in (False, True)]
        sweep = None
        at_zero = maps
    else:
        sweep = angle_sweep(obj, plan, step_deg=theta_step_deg, range_m=range_m, step_m=step_m)
        maps = [m for pair in zip(sweep.direct, sweep.compensated) for m in pair]
        zero = int(np.flatnonzero(sweep.dtheta_deg == 0.0)[0])
        at_zero = [sweep.direct[zero], sweep.compensated[zero]]
    rows = [row for m in maps for row in m.rows()]
    document = {
        "object": obj.name,
        "approach": plan.approach,
        "fingers": list(plan.finger_names),
        "plan_dq": float(plan.dq),
        "range_mm": to_mm(range_m),
        "step_mm": to_mm(step_m),
        "overtravel_mm": to_mm(OVERTRAVEL),
        "summary": [m.summary() for m in maps],
        "rows": rows,
    }
    name = obj.name
    files = {
        out_dir / f"{name}_direct.png": _map_figure(at_zero[0], step_m),
        out_dir / f"{name}_compensated.png": _map_figure(at_zero[1], step_m),
    }
    if sweep is not None:
        files[out_dir / f"{name}_angle_sweep.png"] = _sweep_figure(sweep)
    files[out_dir / f"{name}_maps.csv"] = _csv_text(rows).encode()
    files[out_dir / f"{name}_maps.json"] = (json.dumps(document, indent=1, allow_nan=False)
                                             + "\n").encode()
    out_dir.mkdir(parents=True, exist_ok=True)
    write_atomically(files)
    return tuple(files)
