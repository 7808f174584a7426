"""The one pose-error definition: X_WO = X_WT · X_TO_nominal · [Rz(Δθ) | (Δx, Δy, 0)]."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix

from adagrasp_drake import objects
from adagrasp_drake.objects.pose import PoseError, true_object_pose


def test_shift_is_expressed_in_the_nominal_object_frame():
    X_WT = RigidTransform([0.6, 0.0, 0.0])
    X_TO = RigidTransform(RotationMatrix.MakeZRotation(math.pi / 2), [0.1, 0.0, 0.0])
    X_WO = true_object_pose(X_WT, X_TO, PoseError(0.01, 0.0, math.radians(10)))
    # +Δx along the nominal object x, which points along world +y here.
    assert X_WO.translation() == pytest.approx([0.7, 0.01, 0.0], abs=1e-12)
    yaw = math.atan2(X_WO.rotation().matrix()[1, 0], X_WO.rotation().matrix()[0, 0])
    assert yaw == pytest.approx(math.pi / 2 + math.radians(10))


def test_from_user_converts_millimetres_and_degrees():
    error = PoseError.from_user(dx_mm=18.0, dy_mm=-5.0, dtheta_deg=30.0)
    assert (error.dx, error.dy) == pytest.approx((0.018, -0.005))
    assert error.dtheta == pytest.approx(math.pi / 6)
    assert error.shift == pytest.approx(math.hypot(0.018, 0.005))


@pytest.mark.parametrize("dx_mm, dy_mm, field", [(50.1, 0, "dx_mm"), (0, -60, "dy_mm")])
def test_shift_outside_the_workspace_is_rejected_naming_the_field(dx_mm, dy_mm, field):
    with pytest.raises(ValueError, match=rf"pose_error\.{field} .*\[-50, 50\] mm"):
        PoseError.from_user(dx_mm, dy_mm).validate(objects.get("sphere_d72"))


def test_shift_at_the_workspace_edge_is_accepted():
    PoseError.from_user(50.0, -50.0).validate(objects.get("sphere_d72"))


def test_nan_is_rejected_naming_the_field():
    with pytest.raises(ValueError, match=r"pose_error\.dy_mm must be a finite number"):
        PoseError.from_user(0.0, float("nan"))


def test_rotating_body_takes_no_angle_error():
    with pytest.raises(ValueError, match="rotating body"):
        PoseError.from_user(dtheta_deg=5.0).validate(objects.get("cylinder_d40_h200"))


@pytest.mark.parametrize("name, limit_deg", [("cuboid_40x60x200", 90.0), ("prism_s50_h120", 60.0)])
def test_angle_error_is_limited_to_half_the_symmetry_period(name, limit_deg):
    obj = objects.get(name)
    PoseError.from_user(dtheta_deg=limit_deg).validate(obj)
    with pytest.raises(ValueError, match=rf"\[-{limit_deg:g}, {limit_deg:g}\] deg"):
        PoseError.from_user(dtheta_deg=limit_deg + 0.5).validate(obj)


def test_square_cuboid_allows_45_degrees():
    square = objects.make("cuboid", size_x=0.05, size_y=0.05, height=0.1)
    with pytest.raises(ValueError, match=r"\[-45, 45\] deg"):
        PoseError.from_user(dtheta_deg=46.0).validate(square)


def test_transform_is_rotation_then_shift():
    X = PoseError(0.01, 0.02, 0.3).transform()
    assert X.translation() == pytest.approx([0.01, 0.02, 0.0])
    assert np.allclose(X.rotation().matrix(), RotationMatrix.MakeZRotation(0.3).matrix())
