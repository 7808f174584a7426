"""The object pose error: one definition for the whole project.

The object's true pose on the table is ``X_WO = X_WT · X_TO_nominal · [Rz(Δθ) | (Δx, Δy, 0)]``: a
shift in the table plane and a turn about the object's own vertical axis, both expressed in the
nominal object frame. Valid ranges: ``|Δx|, |Δy| <= MAX_SHIFT``; ``Δθ`` within the shape's half
symmetry period; rotating bodies take no ``Δθ``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pydrake.math import RigidTransform, RotationMatrix

MAX_SHIFT = 0.050
"""Largest |Δx| or |Δy| of the workspace, m."""


@dataclass(frozen=True)
class PoseError:
    """Shift ``dx, dy`` (m) and turn ``dtheta`` (rad) of the object from its nominal pose."""

    dx: float = 0.0
    dy: float = 0.0
    dtheta: float = 0.0

    @classmethod
    def from_user(
        cls, dx_mm: float = 0.0, dy_mm: float = 0.0, dtheta_deg: float = 0.0
    ) -> PoseError:
        """The error from millimetres and degrees, as a person types them."""
        for field, value in (("dx_mm", dx_mm), ("dy_mm", dy_mm), ("dtheta_deg", dtheta_deg)):
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"pose_error.{field} must be a finite number, got {value!r}")
        return cls(dx_mm / 1000.0, dy_mm / 1000.0, math.radians(dtheta_deg))

    @property
    def shift(self) -> float:
        """``Δp = sqrt(Δx² + Δy²)``, m."""
        return math.hypot(self.dx, self.dy)

    def validate(self, obj) -> PoseError:
        """Check the error against the workspace and ``obj``'s symmetry; return self.

        Raises ``ValueError`` naming the field (in the user's units) and the allowed range.
        """
        limit_mm = MAX_SHIFT * 1000.0
        for field, value in (("dx_mm", self.dx), ("dy_mm", self.dy)):
            if not math.isfinite(value) or abs(value) > MAX_SHIFT + 1e-12:
                raise ValueError(
                    f"pose_error.{field} = {value * 1000.0:g} is outside the workspace "
                    f"[-{limit_mm:g}, {limit_mm:g}] mm"
                )
        if not math.isfinite(self.dtheta):
            raise ValueError(f"pose_error.dtheta_deg must be finite, got {self.dtheta!r}")
        if obj.rotating:
            if self.dtheta != 0.0:
                raise ValueError(
                    f"pose_error.dtheta_deg = {math.degrees(self.dtheta):g}: {obj.name} is a "
                    "rotating body and takes no angle error (allowed: 0)"
                )
        elif abs(self.dtheta) > obj.max_dtheta + 1e-12:
            limit = math.degrees(obj.max_dtheta)
            raise ValueError(
                f"pose_error.dtheta_deg = {math.degrees(self.dtheta):g} is outside "
                f"[-{limit:g}, {limit:g}] deg, half the symmetry period of {obj.name}"
            )
        return self

    def then(self, other: PoseError) -> PoseError:
        """The error ``T(self) · T(other)``: ``other`` expressed in the frame ``self`` moved to."""
        c, s = math.cos(self.dtheta), math.sin(self.dtheta)
        return PoseError(self.dx + c * other.dx - s * other.dy,
                         self.dy + s * other.dx + c * other.dy, self.dtheta + other.dtheta)

    def relative_to(self, base: PoseError) -> PoseError:
        """The error ``T(base)^-1 · T(self)``: what is left of ``self`` once ``base`` is undone."""
        c, s = math.cos(base.dtheta), math.sin(base.dtheta)
        ex, ey = self.dx - base.dx, self.dy - base.dy
        return PoseError(c * ex + s * ey, -s * ex + c * ey, self.dtheta - base.dtheta)

    def transform(self) -> RigidTransform:
        """``[Rz(Δθ) | (Δx, Δy, 0)]``: the true object frame in the nominal one."""
        return RigidTransform(RotationMatrix.MakeZRotation(self.dtheta), [self.dx, self.dy, 0.0])


def true_object_pose(X_WT: RigidTransform, X_TO_nominal: RigidTransform,
                     error: PoseError) -> RigidTransform:
    """``X_WO = X_WT · X_TO_nominal · [Rz(Δθ) | (Δx, Δy, 0)]``."""
    return X_WT.multiply(X_TO_nominal).multiply(error.transform())
