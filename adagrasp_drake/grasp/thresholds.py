"""The compensation thresholds ε1, ε2 and θ_ε of an object, read off its grasp-quality maps.

Our reconstruction of the paper's three intervals on ``Δp = sqrt(Δx² + Δy²)``:
:func:`derive_compensation` gives one object's rule (see its docstring for the exact
definitions), :func:`compensation_table` the rules of the catalog, which
``adagrasp compensation --out diagrams/compensation.yaml`` writes
(:mod:`adagrasp_drake.grasp.compensation` holds the table and the decision made with it).

Lengths are m and angles rad inside; the table uses mm and degrees, in fields named ``_mm`` and
``_deg``.
"""

from __future__ import annotations

import math

import numpy as np

from adagrasp_drake import objects
from adagrasp_drake.grasp.compensation import (RING_SHARE, SECTOR_WIDTH_DEG, THETA_EPS_STEP_DEG,
                                               CompensationTable, ObjectCompensation,
                                               PlanFailure)
from adagrasp_drake.grasp.kinematic_grasp import OVERTRAVEL, GraspSimulator
from adagrasp_drake.grasp.maps import (RANGE, STEP, check_angle_step, check_grid,
                                       grasp_simulator, simulated_map, to_mm)
from adagrasp_drake.grasp.planning import GraspPlan, planned_grasp
from adagrasp_drake.objects import ObjectModel
from adagrasp_drake.objects.pose import PoseError


def _ring_passes(ok: np.ndarray, share: float) -> bool:
    """Whether a ring's squares ``ok`` pass: at least ``share`` of them are ok, or, in a ring of
    three squares or more, all but one (the others outvote it); a ring without squares passes."""
    bad = int(np.count_nonzero(~ok))
    return bad <= max(math.floor((1.0 - share) * len(ok) + 1e-9), 1 if len(ok) >= 3 else 0)


def _tolerated_radius(shift: np.ndarray, ok: np.ndarray, range_m: float, ring_m: float,
                      share: float = RING_SHARE) -> tuple[float, bool]:
    """The largest ring radius ``ρ = k ring_m <= range_m`` such that the centre square is ``ok``
    and every ring of squares inside ``ρ`` (shifts in ``((j - 1) ring_m, j ring_m]``, j <= k)
    passes :func:`_ring_passes`; and whether every ring within the range passes (the value is
    then capped). So one bad square among three or more never caps the radius, as it would if
    every square had to pass, and a ring of twenty squares tolerates two."""
    inside = shift <= range_m + 1e-12
    shift, ok = shift[inside], ok[inside]
    ring = np.ceil(shift / ring_m - 1e-9).astype(int)
    if not ok[ring == 0].all():
        return 0.0, False
    last = int(math.floor(range_m / ring_m + 1e-9))
    for k in range(1, last + 1):
        if not _ring_passes(ok[ring == k], share):
            return (k - 1) * ring_m, False
    return last * ring_m, True


def _sector_centres(width_deg: float) -> list[float]:
    """Centres of the shift-direction sectors, degrees: 0, width, 2 width ... below 360."""
    return [round(float(c), 9) for c in np.arange(0.0, 360.0 - 1e-9, width_deg)]


def _sector_masks(dx: np.ndarray, dy: np.ndarray, width_deg: float) -> list[np.ndarray]:
    """The squares of each sector: shift direction within half the width of its centre (a
    square on a boundary is in both neighbours, the centre square in all)."""
    direction = np.degrees(np.arctan2(dy, dx))
    centre_square = np.hypot(dx, dy) < 1e-12
    return [centre_square | (np.abs((direction - c + 180.0) % 360.0 - 180.0)
                             <= width_deg / 2 + 1e-9)
            for c in _sector_centres(width_deg)]


def _theta_eps(simulator: GraspSimulator, step_deg: float) -> float:
    """The largest |Δθ| (deg, on the step grid) such that the zero-shift direct grasp is force
    closure for every angle of both signs up to it."""
    limit = math.degrees(simulator.obj.max_dtheta)
    n = int(math.floor(limit / step_deg + 1e-9))
    angles = np.arange(1, n + 1) * step_deg
    errors = [PoseError(0.0, 0.0, sign * math.radians(a)) for a in angles for sign in (1.0, -1.0)]
    fc = np.array([g.region == "fc" for g in simulator.simulate_many(errors)]).reshape(-1, 2)
    failing = np.flatnonzero(~fc.all(axis=1))
    k = failing[0] if len(failing) else n
    return float(round(k * step_deg, 9))


def derive_compensation(obj: ObjectModel, plan: GraspPlan | None = None, *,
                        range_m: float = RANGE, step_m: float = STEP,
                        sector_width_deg: float = SECTOR_WIDTH_DEG,
                        theta_step_deg: float = THETA_EPS_STEP_DEG) -> ObjectCompensation:
    """The compensation rule of ``obj`` from its direct and compensated maps at Δθ = 0.

    On the squares with ``Δp <= range_m`` (a disc the grid covers completely), grouped in rings
    of ``Δp`` one grid step wide (the centre square alone, then ``(0, step]``, ``(step, 2 step]``
    ...):

    - ``ε1`` = the largest ring radius ``ρ`` such that the zero-shift square and, in every ring
      within ``ρ``, at least :data:`RING_SHARE` of the squares, or all but one of three or more,
      are reg_fc in the direct map (no compensation needed);
    - ``ε2`` = the largest ``ρ >= ε1`` such that the same holds in the compensated map for every
      ring beyond ``ε1`` (squares within ``ε1`` are not compensated and count as passing, so
      ``ε1 <= ε2`` always); beyond ``ε2`` the arm moves;
    - the same per sector of shift directions ``sector_width_deg`` wide (centres 0°, 45°, ... in
      the nominal object frame; the centre square belongs to every sector), on its own squares
      (a sector's ring holds one to six of them);
    - non-rotating bodies: ``θ_ε`` = the largest |Δθ| on a ``theta_step_deg`` grid such that the
      zero-shift direct grasp is reg_fc at every angle of both signs up to it.

    A share of the ring instead of every square, so that one bad square does not cap a range:
    with every square required, a single failing square at 14.1 mm sent the paper's experiment
    1 (Δp 18 mm) to the arm. Values are multiples of the grid step; when every ring within the
    disc passes the value is ``range_m`` and flagged capped. Raises ``ValueError`` as
    :func:`adagrasp_drake.grasp.maps.quality_map`, for a bad angle step or a sector width that
    does not divide 360°.
    """
    range_m, step_m = check_grid(range_m, step_m)
    theta_step_deg = check_angle_step("theta_step_deg", theta_step_deg)
    if not (isinstance(sector_width_deg, (int, float)) and math.isfinite(sector_width_deg)
            and 0.0 < sector_width_deg <= 360.0 and (360.0 / sector_width_deg) % 1.0 < 1e-9):
        raise ValueError(f"sector_width_deg must divide 360, got {sector_width_deg!r}")
    simulator = grasp_simulator(obj, plan)
    direct = simulated_map(simulator, range_m, step_m, 0.0, "direct")
    compensated = simulated_map(simulator, range_m, step_m, 0.0, "compensated")
    shift = np.hypot(direct.dx, direct.dy)
    direct_ok, compensated_ok = direct.fc_mask, compensated.fc_mask

    def rule(mask: np.ndarray) -> tuple[float, bool, float, bool]:
        eps1, capped1 = _tolerated_radius(shift[mask], direct_ok[mask], range_m, step_m)
        ok = np.where(shift[mask] <= eps1 + 1e-12, True, compensated_ok[mask])
        eps2, capped2 = _tolerated_radius(shift[mask], ok, range_m, step_m)
        return eps1, capped1, eps2, capped2

    per_sector = [rule(mask) for mask in _sector_masks(direct.dx, direct.dy, sector_width_deg)]
    eps1, capped1, eps2, capped2 = rule(np.ones(len(shift), dtype=bool))
    return ObjectCompensation(
        object=obj.name,
        approach=simulator.plan.approach,
        fingers=list(simulator.plan.finger_names),
        plan_dq=round(float(simulator.plan.dq), 9),
        eps1_mm=round(eps1 * 1000.0, 3),
        eps2_mm=round(eps2 * 1000.0, 3),
        eps1_capped=capped1,
        eps2_capped=capped2,
        sector_eps1_mm=[round(s[0] * 1000.0, 3) for s in per_sector],
        sector_eps2_mm=[round(s[2] * 1000.0, 3) for s in per_sector],
        theta_eps_deg=None if obj.rotating else _theta_eps(simulator, theta_step_deg),
        direct_reg_fc=direct.reg_fc,
        compensated_reg_fc=compensated.reg_fc,
    )


def compensation_table(names: list[str] | None = None, *, range_m: float = RANGE,
                       step_m: float = STEP, progress=None) -> CompensationTable:
    """The compensation rules of the catalog objects (or of ``names``); objects whose planning
    fails are listed in ``failures`` with the planner's message. ``progress(name)`` is called
    before each object if given. Raises ``ValueError`` for an unknown name or a bad grid."""
    range_m, step_m = check_grid(range_m, step_m)
    models = list(objects.catalog()) if names is None else [objects.get(n) for n in names]
    table = CompensationTable(range_mm=to_mm(range_m), step_mm=to_mm(step_m),
                              overtravel_mm=to_mm(OVERTRAVEL))
    for obj in models:
        if progress is not None:
            progress(obj.name)
        try:
            plan = planned_grasp(obj.name)
        except ValueError as error:
            table.failures.append(PlanFailure(obj.name, str(error)))
            continue
        table.objects.append(derive_compensation(obj, plan, range_m=range_m, step_m=step_m))
    table.sector_directions_deg = _sector_centres(SECTOR_WIDTH_DEG)
    return table
