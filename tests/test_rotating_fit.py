"""The fit of rotating bodies: exact axes, the paper's sphere, two contacts with normals, collinear
and ambiguous contacts."""

import math

import numpy as np
import pytest
from pydrake.math import RotationMatrix

from adagrasp_drake import objects
from adagrasp_drake.objects.pose import PoseError
from adagrasp_drake.sensing.estimation import (
    Contact,
    estimate_pose_error,
    side_surface_points,
)
from estimation_cases import (
    IDENTITY,
    SPHERE_4,
    YAWED,
    assert_exact,
    world_contacts,
)

def test_paper_sphere_at_15_minus_10_mm_is_recovered_from_four_contacts():
    obj = objects.get("sphere_d72")
    error = PoseError.from_user(dx_mm=15.0, dy_mm=-10.0)
    points, _, _ = world_contacts(obj, side_surface_points(obj, SPHERE_4), error, YAWED)
    estimate = estimate_pose_error(obj, YAWED, points)
    assert_exact(obj, estimate, error)
    # exact: a rotating body's dtheta is the constant 0.0, and as_pose_error passes values through
    assert estimate.dtheta == 0.0
    assert estimate.as_pose_error() == PoseError(estimate.dx, estimate.dy, 0.0)


@pytest.mark.parametrize("name, layout", [
    ("sphere_d72", ((170.0, 0.030), (190.0, 0.034))),
    ("cylinder_d40_h200", ((160.0, 0.090), (200.0, 0.120))),
    ("frustum_d40_d70_h90", ((10.0, 0.030), (60.0, 0.060))),
], ids=["sphere-adjacent", "cylinder", "frustum"])
def test_two_contacts_with_normals_give_a_rotating_body_s_axis(name, layout):
    obj = objects.get(name)
    error = PoseError(0.025, -0.010)
    points, normals, _ = world_contacts(obj, side_surface_points(obj, layout), error, YAWED)
    contacts = [Contact(p, n) for p, n in zip(points, normals)]
    estimate = estimate_pose_error(obj, YAWED, contacts)
    assert_exact(obj, estimate, error)
    assert any("measured normals" in note for note in estimate.notes)


def test_two_contacts_whose_normals_disagree_are_refused():
    obj = objects.get("sphere_d72")
    points, normals, _ = world_contacts(obj, side_surface_points(obj, ((170.0, 0.03),
                                                                        (190.0, 0.034))),
                                         PoseError(0.01, 0.0))
    turned = RotationMatrix.MakeZRotation(math.radians(20.0)).multiply(normals[1])
    estimate = estimate_pose_error(obj, IDENTITY, [Contact(points[0], normals[0]),
                                                    Contact(points[1], turned)])
    assert not estimate.valid
    assert "normals put the axis" in estimate.reason


@pytest.mark.parametrize("name, layout", [
    ("cylinder_d40_h200", ((30.0, 0.08), (30.0, 0.12), (150.0, 0.10))),
    ("sphere_d72", ((0.0, 0.020), (0.0, 0.050), (180.0, 0.036))),
], ids=["cylinder-two-verticals", "sphere-one-vertical-plane"])
def test_horizontally_collinear_contacts_leave_the_circle_centre_undetermined(name, layout):
    obj = objects.get(name)
    points, _, _ = world_contacts(obj, side_surface_points(obj, layout), PoseError(0.01, -0.02))
    estimate = estimate_pose_error(obj, IDENTITY, points)
    assert not estimate.valid
    assert "collinear" in estimate.reason and "circle centre" in estimate.reason
    assert estimate.undetermined == ("dx", "dy")


def test_nearly_collinear_noisy_cylinder_contacts_are_ambiguous():
    obj = objects.get("cylinder_d40_h200")
    layout = ((30.0, 0.08), (30.0, 0.12), (150.0, 0.10))
    points, _, _ = world_contacts(obj, side_surface_points(obj, layout), PoseError(0.01, -0.02))
    points = points + np.random.default_rng(7).normal(0.0, 1e-5, points.shape)
    estimate = estimate_pose_error(obj, IDENTITY, points)
    assert not estimate.valid
    assert "ambiguous" in estimate.reason


def test_measured_normals_tell_nearly_collinear_contacts_from_their_mirror_image():
    obj = objects.get("cylinder_d40_h200")
    layout = ((30.0, 0.08), (30.0, 0.12), (150.0, 0.10))
    error = PoseError(0.01, -0.02)
    points, normals, _ = world_contacts(obj, side_surface_points(obj, layout), error)
    points = points + np.random.default_rng(7).normal(0.0, 1e-5, points.shape)
    estimate = estimate_pose_error(obj, IDENTITY, [Contact(p, n) for p, n in zip(points, normals)])
    assert estimate.valid, estimate.reason
    assert math.hypot(estimate.dx - error.dx, estimate.dy - error.dy) < 1e-3
