"""Contact-material constants and Drake's friction combination rule.

Drake gives every collision geometry its own Coulomb coefficient and combines the two of a contact
pair as ``mu = 2 mu1 mu2 / (mu1 + mu2)``. An object in this package states the coefficients that the
*pairs* must have (object-table, object-fingertip); the functions here turn those into the
coefficients each *geometry* gets, so the simulated pairs reproduce the stated values exactly.
"""

from __future__ import annotations

import math
from typing import Protocol

FINGERTIP_MU = 1.0
"""Coulomb coefficient of every fingertip collision geometry (rubber skin); the hand uses it."""

OBJECT_MESH_RESOLUTION_HINT = 0.005
"""``drake:mesh_resolution_hint`` (m) of rigid hydroelastic object spheres and cylinders.

Only curved primitives are tessellated by Drake; boxes and the convex meshes of frustums and prisms
are used exactly as they are and carry no hint."""

OBJECT_HUNT_CROSSLEY_DISSIPATION = 3.0
"""``drake:hunt_crossley_dissipation`` (s/m) of object collision geometries."""


class PairFrictions(Protocol):
    """What the geometry coefficients are computed from: an object's two pair coefficients.

    Every :class:`adagrasp_drake.objects.ObjectModel` is one; naming only the two fields keeps
    this module below the shapes, which check their frictions with it.
    """

    friction_table: float
    friction_fingertip: float


def _check_coefficient(field: str, value: float) -> float:
    """``value`` as a float if it is a finite number >= 0, else a ValueError naming ``field``."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{field} must be a finite number >= 0, got {value!r}") from None
    if not math.isfinite(number) or number < 0.0:
        raise ValueError(f"{field} must be a finite number >= 0, got {value!r}")
    return number


def combined_friction(mu1: float, mu2: float) -> float:
    """The Coulomb coefficient Drake uses for a pair of geometries with coefficients ``mu1, mu2``.

    Drake's rule ``2 mu1 mu2 / (mu1 + mu2)`` (0 when both are 0); dimensionless. Raises ValueError
    if either coefficient is negative or not finite.
    """
    mu1 = _check_coefficient("mu1", mu1)
    mu2 = _check_coefficient("mu2", mu2)
    total = mu1 + mu2
    return 0.0 if total == 0.0 else 2.0 * mu1 * mu2 / total


def partner_friction(target: float, mu_known: float) -> float:
    """The coefficient a geometry needs so its pair with a ``mu_known`` geometry has ``target``.

    Inverts :func:`combined_friction`: ``mu = target mu_known / (2 mu_known - target)``;
    dimensionless. The combination never reaches ``2 mu_known``, so raises ValueError when
    ``target >= 2 mu_known`` (naming both values), or when a value is negative or not finite.
    """
    target = _check_coefficient("target", target)
    mu_known = _check_coefficient("mu_known", mu_known)
    if target >= 2.0 * mu_known:
        raise ValueError(
            f"target friction {target!r} cannot be reached with a partner of mu_known "
            f"{mu_known!r}: target must be < 2 * mu_known = {2.0 * mu_known!r}"
        )
    return target * mu_known / (2.0 * mu_known - target)


def object_geometry_friction(obj: PairFrictions) -> float:
    """The coefficient of ``obj``'s geometry that gives fingertip pairs ``friction_fingertip``.

    Dimensionless; assumes fingertips carry :data:`FINGERTIP_MU`. Raises ValueError if the object's
    fingertip friction is not reachable (it is for every valid object: they are below 2).
    """
    return partner_friction(obj.friction_fingertip, FINGERTIP_MU)


def table_geometry_friction(obj: PairFrictions) -> float:
    """The coefficient the table geometry needs for the object-table pair's ``friction_table``.

    Dimensionless; the plant builder gives the table this value for the object in the scene. Raises
    ValueError if the table friction is not reachable with the object's geometry coefficient (valid
    objects are checked for that at construction).
    """
    return partner_friction(obj.friction_table, object_geometry_friction(obj))
