"""The hierarchical compensation decision: grasp as is, replan the fingers, or move the arm.

From an estimated pose error (never the true one) and the object's rule derived from its
grasp-quality maps (``diagrams/compensation.yaml``, see :mod:`adagrasp_drake.grasp.maps`): a turn beyond
``theta_eps`` (non-rotating bodies) or a shift ``Δp = sqrt(Δx² + Δy²)`` beyond ``eps2`` moves the
arm; a shift beyond ``eps1`` replans the finger targets; otherwise the grasp goes on as planned.
The shift limits are those of the shift's direction sector where the table has them (the maps
show, e.g., a long cylinder far less tolerant along the approach direction).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

from adagrasp_drake.grasp.maps import CompensationTable, ObjectCompensation, load_compensation_table
from adagrasp_drake.paths import diagrams_dir
from adagrasp_drake.objects.pose import PoseError

ACTIONS = ("none", "fingers", "arm")


@dataclass(frozen=True)
class Decision:
    """What to do about an estimated error: ``action`` in :data:`ACTIONS`, and why."""

    action: str
    reason: str


@lru_cache(maxsize=None)
def shipped_table() -> CompensationTable:
    """The compensation table shipped in ``diagrams/compensation.yaml``, read once."""
    return load_compensation_table(diagrams_dir() / "compensation.yaml")


def rule_for(name: str, table: CompensationTable | None = None) -> ObjectCompensation:
    """The rule of the object called ``name``; ValueError naming ``object`` if the table has none
    (derive one with :func:`adagrasp_drake.grasp.maps.derive_compensation`)."""
    table = table or shipped_table()
    for rule in table.objects:
        if rule.object == name:
            return rule
    raise ValueError(f"object {name!r} has no compensation rule in the table; known: "
                     f"{', '.join(r.object for r in table.objects)}")


def _sector_limits(rule: ObjectCompensation, table: CompensationTable,
                   error: PoseError) -> tuple[float, float, str]:
    """(eps1, eps2) in m for the direction of the shift, and a label of where they came from."""
    directions = table.sector_directions_deg
    if error.shift == 0.0 or not rule.sector_eps1_mm or not directions:
        return rule.eps1_mm / 1000.0, rule.eps2_mm / 1000.0, "all directions"
    heading = math.degrees(math.atan2(error.dy, error.dx)) % 360.0
    gaps = [abs((heading - d + 180.0) % 360.0 - 180.0) for d in directions]
    k = gaps.index(min(gaps))
    return (rule.sector_eps1_mm[k] / 1000.0, rule.sector_eps2_mm[k] / 1000.0,
            f"the {directions[k]:g} deg sector")


def decide(rule: ObjectCompensation, error: PoseError, *, rotating: bool,
           table: CompensationTable | None = None) -> Decision:
    """The compensation for the estimated ``error`` (m, rad) under ``rule``.

    ``rotating`` bodies ignore ``dtheta``. Raises ValueError for a non-finite error.
    """
    for field in ("dx", "dy", "dtheta"):
        if not math.isfinite(getattr(error, field)):
            raise ValueError(f"estimate.{field} must be finite, got {getattr(error, field)!r}")
    table = table or shipped_table()
    if not rotating and rule.theta_eps_deg is not None:
        if abs(math.degrees(error.dtheta)) > rule.theta_eps_deg:
            return Decision("arm", f"|dtheta| = {abs(math.degrees(error.dtheta)):.1f} deg exceeds "
                                   f"theta_eps = {rule.theta_eps_deg:g} deg")
    eps1, eps2, where = _sector_limits(rule, table, error)
    shift_mm = error.shift * 1000.0
    if error.shift <= eps1:
        return Decision("none", f"dp = {shift_mm:.1f} mm <= eps1 = {eps1 * 1000:g} mm ({where})")
    if error.shift <= eps2:
        return Decision("fingers", f"eps1 < dp = {shift_mm:.1f} mm <= eps2 = {eps2 * 1000:g} mm "
                                   f"({where})")
    return Decision("arm", f"dp = {shift_mm:.1f} mm > eps2 = {eps2 * 1000:g} mm ({where})")
