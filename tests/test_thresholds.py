"""The compensation thresholds read off the maps: the tolerated radius, the derived rule."""


import numpy as np
import pytest

from adagrasp_drake import objects
from adagrasp_drake.grasp import thresholds

SPHERE = "sphere_d72"


def _grid(range_m=0.040, step=0.005):
    i = np.arange(-8, 9)
    dx, dy = np.meshgrid(i * step, i * step)
    shift = np.hypot(dx, dy).ravel()
    return shift[shift <= range_m + 1e-12]


def test_the_tolerated_radius_is_the_first_ring_whose_share_of_failing_squares_is_too_large():
    radius = thresholds._tolerated_radius
    shift = _grid()
    ring = np.ceil(shift / 0.005 - 1e-9).astype(int)
    ok = np.ones(len(shift), bool)
    # exact: ring radii are multiples of the step, rounded as k * step
    assert radius(shift, ok, 0.040, 0.005) == (8 * 0.005, True)
    assert radius(shift, ~ok, 0.040, 0.005) == (0.0, False)  # the centre square fails
    one = ok.copy()
    one[np.flatnonzero(ring == 3)[0]] = False  # one bad square in the 16 of (10, 15] mm
    assert radius(shift, one, 0.040, 0.005) == (8 * 0.005, True)
    two = one.copy()
    two[np.flatnonzero(ring == 3)[1]] = False  # two of 16: 87.5 % < 90 %
    assert radius(shift, two, 0.040, 0.005) == (2 * 0.005, False)
    outer = ok.copy()
    outer[np.flatnonzero(ring == 7)[:2]] = False  # two of the 32 of (30, 35] mm: 94 %
    assert radius(shift, outer, 0.040, 0.005) == (8 * 0.005, True)


def test_a_ring_of_one_or_two_squares_fails_on_one_bad_square_and_a_larger_one_outvotes_it():
    passes = thresholds._ring_passes
    assert passes(np.array([], bool), 0.9)
    assert not passes(np.array([False]), 0.9) and not passes(np.array([True, False]), 0.9)
    assert passes(np.array([True, True, False]), 0.9)
    assert not passes(np.array([True, False, False]), 0.9)
    assert passes(np.array([True] * 18 + [False] * 2), 0.9)
    assert not passes(np.array([True] * 17 + [False] * 3), 0.9)


def test_derived_rule_of_the_sphere_has_eps1_at_most_eps2_on_the_grid():
    rule = thresholds.derive_compensation(objects.get(SPHERE))
    assert 0.0 <= rule.eps1_mm <= rule.eps2_mm <= 40.0
    assert len(rule.sector_eps1_mm) == len(rule.sector_eps2_mm) == 8
    assert all(a <= b for a, b in zip(rule.sector_eps1_mm, rule.sector_eps2_mm))
    # exact: every value is a ring radius k * 5 mm rounded to 1 µm by derive_compensation
    rings = {round(5.0 * k, 3) for k in range(9)}
    assert {rule.eps1_mm, rule.eps2_mm, *rule.sector_eps1_mm, *rule.sector_eps2_mm} <= rings
    assert rule.theta_eps_deg is None


@pytest.mark.parametrize("width", [50.0, 0.0, 400.0, float("nan")])
def test_a_sector_width_that_does_not_divide_360_is_refused(width):
    with pytest.raises(ValueError, match="sector_width_deg"):
        thresholds.derive_compensation(objects.get(SPHERE), sector_width_deg=width)
