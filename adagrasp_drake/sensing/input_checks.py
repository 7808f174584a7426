"""Checks of the estimation's inputs: 3-vectors, point arrays, positive numbers and rigid
transforms, each returned as floats or refused with a ValueError naming the field."""

from __future__ import annotations

import math

import numpy as np


def finite_vector(field: str, value, unit: str) -> np.ndarray:
    """``value`` as a read-only finite float 3-vector, else ValueError naming ``field``."""
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{field} must be a finite 3-vector ({unit}), got {value!r}") from None
    if array.shape != (3,) or not np.all(np.isfinite(array)):
        raise ValueError(f"{field} must be a finite 3-vector ({unit}), got {value!r}")
    array.setflags(write=False)
    return array


def positive(field: str, value, unit: str) -> float:
    """``value`` as a finite float > 0, else ValueError naming ``field``."""
    try:
        number = math.nan if isinstance(value, bool) else float(value)
    except (TypeError, ValueError):
        number = math.nan
    if not (math.isfinite(number) and number > 0.0):
        raise ValueError(f"{field} must be a finite number > 0 {unit}, got {value!r}")
    return number


def points_array(field: str, value) -> np.ndarray:
    """``value`` as a finite (N, 3) float array with N >= 1, else ValueError naming ``field``."""
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{field} must be a finite (N, 3) array (m), got {value!r}") from None
    if array.ndim != 2 or array.shape[1] != 3 or len(array) == 0 or not np.all(np.isfinite(array)):
        raise ValueError(f"{field} must be a finite (N, 3) array (m), got shape {array.shape}")
    return array


def inverse_pose(field: str, X) -> tuple[np.ndarray, np.ndarray]:
    """Rotation and translation of the inverse of the rigid transform ``X`` (duck-typed)."""
    try:
        matrix = np.asarray(X.GetAsMatrix4(), dtype=float)
    except AttributeError:
        raise ValueError(f"{field} must be a pydrake RigidTransform, got {X!r}") from None
    rotation = matrix[:3, :3]
    return rotation.T, -rotation.T @ matrix[:3, 3]

