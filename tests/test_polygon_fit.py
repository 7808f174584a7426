"""The fit of cuboids and prisms: exact poses, the paper's cuboid, contacts on one face or on
parallel faces, face assignment by the measured normal."""

import math

import pytest

from adagrasp_drake import objects
from adagrasp_drake.objects.pose import PoseError
from adagrasp_drake.sensing.estimation import (
    Contact,
    estimate_pose_error,
    side_surface_points,
)
from estimation_cases import (
    CUBOID_4_FACES,
    CUBOID_5,
    IDENTITY,
    THUMB_VS_FINGERS,
    YAWED,
    assert_exact,
    world_contacts,
)

def test_paper_cuboid_at_minus_20_degrees_is_recovered_from_five_contacts():
    obj = objects.get("cuboid_40x60x200")
    error = PoseError.from_user(dx_mm=7.5, dy_mm=12.5, dtheta_deg=-20.0)
    points, _, _ = world_contacts(obj, side_surface_points(obj, CUBOID_5), error, YAWED)
    estimate = estimate_pose_error(obj, YAWED, points)
    assert_exact(obj, estimate, error)
    assert math.degrees(estimate.dtheta) == pytest.approx(-20.0, abs=1e-6)


@pytest.mark.parametrize("layout", [
    ((0, 0.2, 0.1), (0, 0.5, 0.1), (0, 0.8, 0.1)),
    ((0, 0.1, 0.05), (0, 0.4, 0.15), (0, 0.6, 0.1), (0, 0.9, 0.12)),
], ids=["collinear-at-one-height", "several-heights"])
@pytest.mark.parametrize("with_normals", [False, True], ids=["points", "normals"])
def test_contacts_all_on_one_cuboid_face_are_refused(layout, with_normals):
    obj = objects.get("cuboid_40x60x200")
    points, normals, _ = world_contacts(obj, side_surface_points(obj, layout), PoseError(0.01, 0.0))
    contacts = [Contact(p, n) for p, n in zip(points, normals)] if with_normals else points
    estimate = estimate_pose_error(obj, IDENTITY, contacts)
    assert not estimate.valid
    assert "one face" in estimate.reason
    assert "dy" in estimate.undetermined


@pytest.mark.parametrize("with_normals", [False, True], ids=["points", "normals"])
def test_thumb_against_four_fingers_cannot_see_the_shift_along_the_faces(with_normals):
    obj = objects.get("cuboid_40x60x200")
    error = PoseError(0.008, 0.012, 0.0)
    points, normals, _ = world_contacts(obj, side_surface_points(obj, THUMB_VS_FINGERS), error)
    contacts = [Contact(p, n) for p, n in zip(points, normals)] if with_normals else points
    estimate = estimate_pose_error(obj, IDENTITY, contacts)
    assert not estimate.valid
    assert "parallel" in estimate.reason
    assert estimate.undetermined == ("dy",)
    assert (estimate.dx, estimate.dy, estimate.dtheta) == (0.0, 0.0, 0.0)  # exact: refused, zeros


def test_turned_cuboid_reports_the_undetermined_shift_as_a_direction():
    obj = objects.get("cuboid_40x60x200")
    error = PoseError(0.008, 0.012, math.radians(-20.0))
    points, _, _ = world_contacts(obj, side_surface_points(obj, THUMB_VS_FINGERS), error)
    estimate = estimate_pose_error(obj, IDENTITY, points)
    assert not estimate.valid
    # The faces' tangent, Rz(-20 deg) (0, 1), in the nominal object frame.
    tangent = "the shift along (+0.342, +0.940) in the nominal object frame"
    assert estimate.undetermined == (tangent,)


def test_wrong_face_normal_makes_its_contact_an_outlier():
    obj = objects.get("cuboid_40x60x200")
    error = PoseError(0.0075, 0.0125, math.radians(-20.0))
    points, normals, _ = world_contacts(obj, side_surface_points(obj, CUBOID_4_FACES), error)
    contacts = [Contact(p, n) for p, n in zip(points, normals)]
    contacts[3] = Contact(points[3], normals[1], finger="little")  # on the +y end, says +x side
    estimate = estimate_pose_error(obj, IDENTITY, contacts)
    assert estimate.valid, estimate.reason
    assert estimate.rejected == (3,)
    assert estimate.dx == pytest.approx(error.dx, abs=1e-8)
