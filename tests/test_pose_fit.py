"""What both fits share: angle wrapping, the naming of undetermined directions, collinear
contacts and the pose Jacobian of a signed distance."""

import math

import numpy as np
import pytest

from adagrasp_drake import objects
from adagrasp_drake.sensing.pose_fit import (
    Refusal,
    check_not_collinear,
    describe_null,
    length_scale,
    pose_jacobian,
    wrap,
)


def test_wrap_moves_an_angle_by_whole_periods_into_the_half_range():
    quarter = 0.5 * math.pi
    assert wrap(0.3 + 3.0 * quarter, quarter) == pytest.approx(0.3, abs=1e-12)
    assert wrap(-0.3 - 2.0 * quarter, quarter) == pytest.approx(-0.3, abs=1e-12)


def test_an_axis_aligned_null_direction_is_named_and_another_is_described():
    assert describe_null(np.array([[0.0], [1.0], [0.0]]), (0, 1, 2), 0.05) == ("dy",)
    diagonal = np.array([[1.0], [1.0]]) / math.sqrt(2.0)
    assert describe_null(diagonal, (0, 1), 1.0) == (
        "the shift along (+0.707, +0.707) in the nominal object frame",)


def test_collinear_contacts_are_refused_naming_what_they_leave_open():
    points = np.array([[0.0, 0.0, 0.1], [0.01, 0.02, 0.05], [0.02, 0.04, 0.12]])
    with pytest.raises(Refusal) as rotating:
        check_not_collinear(points, rotating=True)
    assert rotating.value.undetermined == ("dx", "dy")
    with pytest.raises(Refusal) as polygon:
        check_not_collinear(points, rotating=False)
    assert polygon.value.undetermined == (
        "the shift along (+0.447, +0.894) in the nominal object frame",)


def test_pose_jacobian_is_minus_the_normal_and_minus_the_moment():
    jacobian = pose_jacobian(np.array([[0.02, 0.0]]), np.array([[0.0, 1.0]]))
    assert jacobian.tolist() == [[-0.0, -1.0, -0.02]]  # exact: products of 0, 1 and 0.02


def test_length_scale_is_the_circumradius_of_a_polygon_and_1_for_a_rotating_body():
    assert length_scale(objects.get("cuboid_40x60x200")) == pytest.approx(math.hypot(0.02, 0.03))
    assert length_scale(objects.get("sphere_d72")) == 1.0
