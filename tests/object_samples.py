"""Objects and helpers shared by the tests of the objects package."""

import numpy as np

from adagrasp_drake import objects

CATALOG = objects.catalog()
ONE_PER_KIND = (
    "sphere_d72",
    "cylinder_d40_h200",
    "frustum_d60_d30_h100",
    "frustum_d40_d70_h90",
    "cone_d60_h100",
    "cuboid_40x60x200",
    "prism_s50_h120",
)
"""One object of each kind of solid: the cup-shaped frustum and the cone count as their own."""
ROTATING_KINDS = [name for name in ONE_PER_KIND if objects.get(name).rotating]
ROUNDING_M = 1e-12
"""Tolerance (m) on a distance or point computed in floating point against a hand-computed one:
far above rounding (~1e-17 m on these ~0.1 m objects, times a few operations of norms, BLAS
matrix products, square roots and NumPy's CPU-dispatched trigonometry), far below any geometric
error a test looks for."""


def cloud(obj, n, seed):
    """Points in a box 1.5 times the object's extent around it (both inside and outside)."""
    rho = obj.max_distance_from_com
    rng = np.random.default_rng(seed)
    return obj.p_OCm + rng.uniform(-1.5 * rho, 1.5 * rho, size=(n, 3))

