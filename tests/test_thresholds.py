"""The compensation thresholds read off the maps: the tolerated radius, the derived rule."""

import math

import numpy as np
import pytest

from adagrasp_drake import objects
from adagrasp_drake.grasp import thresholds

SPHERE = "sphere_d72"


def test_tolerated_radius_is_the_largest_shift_before_the_first_failing_square():
    shift = np.array([0.0, 0.005, 0.005, 0.00707, 0.010, 0.0112, 0.050])
    ok = np.array([True, True, True, True, False, True, False])
    radius = thresholds._tolerated_radius
    # exact: the radius is one of the given shifts, passed through
    assert radius(shift, ok, 0.040) == (0.00707, False)
    assert radius(shift, np.ones(7, bool) & (shift < 0.04), 0.040) == (0.0112, True)
    assert radius(shift, ~np.ones(7, bool), 0.040) == (0.0, False)


def test_derived_rule_of_the_sphere_has_eps1_at_most_eps2_on_the_grid():
    rule = thresholds.derive_compensation(objects.get(SPHERE))
    assert 0.0 <= rule.eps1_mm <= rule.eps2_mm <= 40.0
    assert len(rule.sector_eps1_mm) == len(rule.sector_eps2_mm) == 8
    # exact: every value is a grid distance rounded to 1 µm by derive_compensation (far from a
    # rounding tie: 5 sqrt(i² + j²) mm), so the rounding hides its last bit
    assert rule.eps1_mm == min(rule.sector_eps1_mm)
    assert all(a <= b for a, b in zip(rule.sector_eps1_mm, rule.sector_eps2_mm))
    grid = {round(5.0 * math.hypot(i, j), 3) for i in range(9) for j in range(9)}
    assert {rule.eps1_mm, rule.eps2_mm, *rule.sector_eps2_mm} <= grid
    assert rule.theta_eps_deg is None


@pytest.mark.parametrize("width", [50.0, 0.0, 400.0, float("nan")])
def test_a_sector_width_that_does_not_divide_360_is_refused(width):
    with pytest.raises(ValueError, match="sector_width_deg"):
        thresholds.derive_compensation(objects.get(SPHERE), sector_width_deg=width)
