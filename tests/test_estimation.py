"""Pose-error estimation from contact points: exact recovery, efficiency, refusals, outliers."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix

from adagrasp_drake import objects
from adagrasp_drake.sensing.estimation import (
    DEFAULT_OUTLIER_THRESHOLD,
    Contact,
    PoseErrorEstimate,
    cramer_rao_bound,
    estimate_pose_error,
    position_rms_bound,
    side_surface_points,
)
from adagrasp_drake.objects.pose import PoseError

IDENTITY = RigidTransform()
YAWED = RigidTransform(RotationMatrix.MakeZRotation(0.7), [0.55, -0.12, 0.03])
"""A nominal object pose turned 40 degrees and away from the world origin."""

# Rotating bodies: (azimuth deg, height m) on the side surface, in the true object frame.
SPHERE_4 = ((0.0, 0.041), (110.0, 0.028), (200.0, 0.046), (290.0, 0.036))
CYLINDER_4 = ((0.0, 0.090), (120.0, 0.110), (200.0, 0.100), (280.0, 0.095))
FRUSTUM_4 = ((10.0, 0.030), (130.0, 0.060), (250.0, 0.045), (300.0, 0.070))
CONE_3 = ((0.0, 0.030), (120.0, 0.050), (240.0, 0.040))
# Cuboids and prisms: (face, fraction along the face, height m); cuboid faces +x, +y, -x, -y.
CUBOID_5 = ((2, 0.3, 0.10), (2, 0.7, 0.10), (0, 0.3, 0.10), (0, 0.7, 0.10), (3, 0.5, 0.10))
"""Two fingertips on each long side of the 40 x 60 cuboid, one on an end (three faces)."""
CUBOID_4_FACES = ((2, 0.5, 0.10), (0, 0.25, 0.12), (0, 0.75, 0.08), (1, 0.5, 0.10), (3, 0.5, 0.11))
THUMB_VS_FINGERS = ((2, 0.5, 0.10),
                    (0, 0.15, 0.10), (0, 0.38, 0.10), (0, 0.62, 0.10), (0, 0.85, 0.10))
"""The thumb on the -x face against four fingers on the +x face: parallel normals only."""
PRISM_5 = ((0, 0.3, 0.06), (0, 0.7, 0.06), (1, 0.3, 0.06), (1, 0.7, 0.06), (2, 0.5, 0.06))
PRISM_6 = tuple((face, s, 0.06) for face in range(3) for s in (0.25, 0.75))


def _world_contacts(obj, points_O, error, X_WO_nominal=IDENTITY):
    """World points and outward normals of object-frame surface points at the true pose."""
    X_WO = X_WO_nominal.multiply(error.transform())
    _, normals_O = obj.closest_surface_point(points_O)
    return X_WO.multiply(points_O.T).T, normals_O @ X_WO.rotation().matrix().T, X_WO


def _angle_error(obj, estimate, error):
    """Estimated minus true angle, wrapped into the symmetry period (rad)."""
    period = obj.symmetry_period
    if period is None:
        return estimate.dtheta - error.dtheta
    diff = estimate.dtheta - error.dtheta
    return diff - period * round(diff / period)


def _assert_exact(obj, estimate, error):
    assert estimate.valid, estimate.reason
    assert estimate.dx == pytest.approx(error.dx, abs=1e-8)
    assert estimate.dy == pytest.approx(error.dy, abs=1e-8)
    assert abs(_angle_error(obj, estimate, error)) < 1e-8
    assert estimate.residual_rms < 1e-8


EXACT_CASES = [
    ("sphere_d72", SPHERE_4, PoseError(0.015, -0.010)),
    ("sphere_d72", SPHERE_4, PoseError(-0.045, 0.045)),
    ("cylinder_d40_h200", CYLINDER_4, PoseError(-0.030, 0.020)),
    ("cylinder_d40_h200", CYLINDER_4, PoseError(0.0, 0.0)),
    ("frustum_d60_d30_h100", FRUSTUM_4, PoseError(0.020, 0.040)),
    ("cone_d60_h100", CONE_3, PoseError(-0.012, -0.033)),
    ("cuboid_40x60x200", CUBOID_5, PoseError(0.0075, 0.0125, math.radians(-20.0))),
    ("cuboid_40x60x200", CUBOID_5, PoseError(-0.030, 0.030, math.radians(85.0))),
    ("cuboid_40x60x200", CUBOID_4_FACES, PoseError(0.045, -0.045, math.radians(-60.0))),
    ("cuboid_40x60x200", CUBOID_4_FACES, PoseError(0.0, 0.0, 0.0)),
    ("block_31x62x100", ((2, 0.3, 0.05), (2, 0.7, 0.05), (0, 0.3, 0.05), (0, 0.7, 0.05),
                         (3, 0.5, 0.05)), PoseError(0.010, -0.025, math.radians(40.0))),
    ("prism_s50_h120", PRISM_5, PoseError(0.010, -0.020, math.radians(50.0))),
    ("prism_s50_h120", PRISM_5, PoseError(-0.025, 0.005, math.radians(-15.0))),
]


@pytest.mark.parametrize("with_normals", [False, True], ids=["points", "normals"])
@pytest.mark.parametrize("X_WO_nominal", [IDENTITY, YAWED], ids=["identity", "yawed"])
@pytest.mark.parametrize("name, layout, error", EXACT_CASES,
                         ids=[f"{c[0]}-{i}" for i, c in enumerate(EXACT_CASES)])
def test_noise_free_contacts_give_the_exact_pose_error(name, layout, error, X_WO_nominal,
                                                       with_normals):
    obj = objects.get(name)
    points, normals, _ = _world_contacts(obj, side_surface_points(obj, layout), error, X_WO_nominal)
    contacts = [Contact(p, n) for p, n in zip(points, normals)] if with_normals else points
    estimate = estimate_pose_error(obj, X_WO_nominal, contacts)
    _assert_exact(obj, estimate, error)
    assert estimate.contacts_used == tuple(range(len(layout)))
    assert estimate.rejected == () and estimate.undetermined == ()


def test_paper_sphere_at_15_minus_10_mm_is_recovered_from_four_contacts():
    obj = objects.get("sphere_d72")
    error = PoseError.from_user(dx_mm=15.0, dy_mm=-10.0)
    points, _, _ = _world_contacts(obj, side_surface_points(obj, SPHERE_4), error, YAWED)
    estimate = estimate_pose_error(obj, YAWED, points)
    _assert_exact(obj, estimate, error)
    # exact: a rotating body's dtheta is the constant 0.0, and as_pose_error passes values through
    assert estimate.dtheta == 0.0
    assert estimate.as_pose_error() == PoseError(estimate.dx, estimate.dy, 0.0)


def test_paper_cuboid_at_minus_20_degrees_is_recovered_from_five_contacts():
    obj = objects.get("cuboid_40x60x200")
    error = PoseError.from_user(dx_mm=7.5, dy_mm=12.5, dtheta_deg=-20.0)
    points, _, _ = _world_contacts(obj, side_surface_points(obj, CUBOID_5), error, YAWED)
    estimate = estimate_pose_error(obj, YAWED, points)
    _assert_exact(obj, estimate, error)
    assert math.degrees(estimate.dtheta) == pytest.approx(-20.0, abs=1e-6)


NOISE_CASES = [
    ("sphere_d72", SPHERE_4, PoseError(0.015, -0.010)),
    ("cylinder_d40_h200", CYLINDER_4, PoseError(-0.030, 0.020)),
    ("cuboid_40x60x200", CUBOID_5, PoseError(0.0075, 0.0125, math.radians(-20.0))),
]


@pytest.mark.parametrize("name, layout, error", NOISE_CASES, ids=[c[0] for c in NOISE_CASES])
def test_rms_error_with_1_mm_noise_is_within_1_2_times_the_cramer_rao_bound(name, layout, error):
    obj = objects.get(name)
    sigma = 1e-3
    points, _, X_WO = _world_contacts(obj, side_surface_points(obj, layout), error, YAWED)
    bound = position_rms_bound(obj, X_WO, points, sigma)
    rng = np.random.default_rng(20240611)
    squared = []
    for _ in range(200):
        estimate = estimate_pose_error(obj, YAWED, points + rng.normal(0.0, sigma, points.shape))
        assert estimate.valid, estimate.reason
        squared.append((estimate.dx - error.dx) ** 2 + (estimate.dy - error.dy) ** 2)
    rms = math.sqrt(np.mean(squared))
    assert 0.8 * bound < rms <= 1.2 * bound


def test_cramer_rao_bound_of_four_evenly_spread_cylinder_contacts_is_sigma_squared_over_two():
    obj = objects.get("cylinder_d40_h200")
    layout = tuple((azimuth, 0.1) for azimuth in (0.0, 90.0, 180.0, 270.0))
    error = PoseError(0.01, 0.02)
    points, _, X_WO = _world_contacts(obj, side_surface_points(obj, layout), error, YAWED)
    covariance = cramer_rao_bound(obj, X_WO, points, 0.002)
    assert covariance == pytest.approx(np.eye(2) * 0.002**2 / 2.0, abs=1e-15)
    assert position_rms_bound(obj, X_WO, points, 0.002) == pytest.approx(0.002)


def test_cuboid_bound_counts_the_contacts_that_see_each_shift():
    obj = objects.get("cuboid_40x60x200")
    points, _, X_WO = _world_contacts(obj, side_surface_points(obj, CUBOID_5), PoseError())
    covariance = cramer_rao_bound(obj, X_WO, points, 1e-3)
    # Four contacts on the x faces see dx, one on the y face sees dy; the angle is decoupled.
    assert covariance.shape == (3, 3)
    assert covariance[:2, :2] == pytest.approx(np.diag([1e-6 / 4.0, 1e-6]), abs=1e-15)


def test_knowing_the_angle_lowers_the_position_bound_of_an_asymmetric_layout():
    obj = objects.get("cuboid_40x60x200")
    layout = ((2, 0.3, 0.1), (0, 0.6, 0.1), (0, 0.9, 0.1), (1, 0.2, 0.1), (3, 0.7, 0.1))
    points, _, X_WO = _world_contacts(obj, side_surface_points(obj, layout), PoseError())
    full = cramer_rao_bound(obj, X_WO, points, 1e-3)
    known_angle = cramer_rao_bound(obj, X_WO, points, 1e-3, components="position")
    assert known_angle.shape == (2, 2)
    assert np.trace(known_angle) < 0.99 * np.trace(full[:2, :2])


def test_cramer_rao_bound_refuses_points_that_cannot_see_a_shift():
    obj = objects.get("cuboid_40x60x200")
    points, _, X_WO = _world_contacts(obj, side_surface_points(obj, THUMB_VS_FINGERS), PoseError())
    with pytest.raises(ValueError, match="cannot determine dy"):
        cramer_rao_bound(obj, X_WO, points, 1e-3)


def test_two_contacts_are_refused_with_zero_numbers():
    obj = objects.get("sphere_d72")
    points, _, _ = _world_contacts(obj, side_surface_points(obj, SPHERE_4[:2]), PoseError(0.01, 0.0))
    estimate = estimate_pose_error(obj, IDENTITY, points)
    assert not estimate.valid
    assert "at least 3 contacts, got 2" in estimate.reason
    numbers = (estimate.dx, estimate.dy, estimate.dtheta, estimate.residual_rms)
    assert numbers == (0.0, 0.0, 0.0, 0.0)  # exact: a refusal sets the constants 0.0
    assert estimate.as_pose_error() == PoseError(0.0, 0.0, 0.0)


@pytest.mark.parametrize("name, layout", [
    ("sphere_d72", ((170.0, 0.030), (190.0, 0.034))),
    ("cylinder_d40_h200", ((160.0, 0.090), (200.0, 0.120))),
    ("frustum_d40_d70_h90", ((10.0, 0.030), (60.0, 0.060))),
], ids=["sphere-adjacent", "cylinder", "frustum"])
def test_two_contacts_with_normals_give_a_rotating_body_s_axis(name, layout):
    obj = objects.get(name)
    error = PoseError(0.025, -0.010)
    points, normals, _ = _world_contacts(obj, side_surface_points(obj, layout), error, YAWED)
    contacts = [Contact(p, n) for p, n in zip(points, normals)]
    estimate = estimate_pose_error(obj, YAWED, contacts)
    _assert_exact(obj, estimate, error)
    assert any("measured normals" in note for note in estimate.notes)


def test_two_contacts_whose_normals_disagree_are_refused():
    obj = objects.get("sphere_d72")
    points, normals, _ = _world_contacts(obj, side_surface_points(obj, ((170.0, 0.03),
                                                                        (190.0, 0.034))),
                                         PoseError(0.01, 0.0))
    turned = RotationMatrix.MakeZRotation(math.radians(20.0)).multiply(normals[1])
    estimate = estimate_pose_error(obj, IDENTITY, [Contact(points[0], normals[0]),
                                                    Contact(points[1], turned)])
    assert not estimate.valid
    assert "normals put the axis" in estimate.reason


def test_two_contacts_need_normals_and_a_polygon_needs_three():
    cuboid = objects.get("cuboid_40x60x200")
    points, normals, _ = _world_contacts(cuboid, side_surface_points(cuboid, CUBOID_5[:2]),
                                         PoseError(0.01, 0.0))
    estimate = estimate_pose_error(cuboid, IDENTITY, [Contact(p, n) for p, n in zip(points,
                                                                                    normals)])
    assert not estimate.valid and "at least 3 contacts, got 2" in estimate.reason


@pytest.mark.parametrize("name, layout", [
    ("cylinder_d40_h200", ((30.0, 0.08), (30.0, 0.12), (150.0, 0.10))),
    ("sphere_d72", ((0.0, 0.020), (0.0, 0.050), (180.0, 0.036))),
], ids=["cylinder-two-verticals", "sphere-one-vertical-plane"])
def test_horizontally_collinear_contacts_leave_the_circle_centre_undetermined(name, layout):
    obj = objects.get(name)
    points, _, _ = _world_contacts(obj, side_surface_points(obj, layout), PoseError(0.01, -0.02))
    estimate = estimate_pose_error(obj, IDENTITY, points)
    assert not estimate.valid
    assert "collinear" in estimate.reason and "circle centre" in estimate.reason
    assert estimate.undetermined == ("dx", "dy")


def test_nearly_collinear_noisy_cylinder_contacts_are_ambiguous():
    obj = objects.get("cylinder_d40_h200")
    layout = ((30.0, 0.08), (30.0, 0.12), (150.0, 0.10))
    points, _, _ = _world_contacts(obj, side_surface_points(obj, layout), PoseError(0.01, -0.02))
    points = points + np.random.default_rng(7).normal(0.0, 1e-5, points.shape)
    estimate = estimate_pose_error(obj, IDENTITY, points)
    assert not estimate.valid
    assert "ambiguous" in estimate.reason


def test_measured_normals_tell_nearly_collinear_contacts_from_their_mirror_image():
    obj = objects.get("cylinder_d40_h200")
    layout = ((30.0, 0.08), (30.0, 0.12), (150.0, 0.10))
    error = PoseError(0.01, -0.02)
    points, normals, _ = _world_contacts(obj, side_surface_points(obj, layout), error)
    points = points + np.random.default_rng(7).normal(0.0, 1e-5, points.shape)
    estimate = estimate_pose_error(obj, IDENTITY, [Contact(p, n) for p, n in zip(points, normals)])
    assert estimate.valid, estimate.reason
    assert math.hypot(estimate.dx - error.dx, estimate.dy - error.dy) < 1e-3


@pytest.mark.parametrize("layout", [
    ((0, 0.2, 0.1), (0, 0.5, 0.1), (0, 0.8, 0.1)),
    ((0, 0.1, 0.05), (0, 0.4, 0.15), (0, 0.6, 0.1), (0, 0.9, 0.12)),
], ids=["collinear-at-one-height", "several-heights"])
@pytest.mark.parametrize("with_normals", [False, True], ids=["points", "normals"])
def test_contacts_all_on_one_cuboid_face_are_refused(layout, with_normals):
    obj = objects.get("cuboid_40x60x200")
    points, normals, _ = _world_contacts(obj, side_surface_points(obj, layout), PoseError(0.01, 0.0))
    contacts = [Contact(p, n) for p, n in zip(points, normals)] if with_normals else points
    estimate = estimate_pose_error(obj, IDENTITY, contacts)
    assert not estimate.valid
    assert "one face" in estimate.reason
    assert "dy" in estimate.undetermined


@pytest.mark.parametrize("with_normals", [False, True], ids=["points", "normals"])
def test_thumb_against_four_fingers_cannot_see_the_shift_along_the_faces(with_normals):
    obj = objects.get("cuboid_40x60x200")
    error = PoseError(0.008, 0.012, 0.0)
    points, normals, _ = _world_contacts(obj, side_surface_points(obj, THUMB_VS_FINGERS), error)
    contacts = [Contact(p, n) for p, n in zip(points, normals)] if with_normals else points
    estimate = estimate_pose_error(obj, IDENTITY, contacts)
    assert not estimate.valid
    assert "parallel" in estimate.reason
    assert estimate.undetermined == ("dy",)
    assert (estimate.dx, estimate.dy, estimate.dtheta) == (0.0, 0.0, 0.0)  # exact: refused, zeros


def test_turned_cuboid_reports_the_undetermined_shift_as_a_direction():
    obj = objects.get("cuboid_40x60x200")
    error = PoseError(0.008, 0.012, math.radians(-20.0))
    points, _, _ = _world_contacts(obj, side_surface_points(obj, THUMB_VS_FINGERS), error)
    estimate = estimate_pose_error(obj, IDENTITY, points)
    assert not estimate.valid
    # The faces' tangent, Rz(-20 deg) (0, 1), in the nominal object frame.
    tangent = "the shift along (+0.342, +0.940) in the nominal object frame"
    assert estimate.undetermined == (tangent,)


@pytest.mark.parametrize("name, layout, error, moved", [
    ("sphere_d72", SPHERE_4, PoseError(0.015, -0.010), 2),
    ("cuboid_40x60x200", CUBOID_5, PoseError(0.0075, 0.0125, math.radians(-20.0)), 2),
    ("prism_s50_h120", PRISM_6, PoseError(0.010, -0.020, math.radians(50.0)), 0),
], ids=["sphere", "cuboid", "prism"])
def test_contact_8_mm_off_the_surface_is_rejected_and_the_rest_fit_exactly(name, layout, error,
                                                                           moved):
    obj = objects.get(name)
    points, normals, _ = _world_contacts(obj, side_surface_points(obj, layout), error, YAWED)
    points[moved] += 0.008 * normals[moved]
    estimate = estimate_pose_error(obj, YAWED, points)
    assert estimate.valid, estimate.reason
    assert estimate.rejected == (moved,)
    assert moved not in estimate.contacts_used
    assert any("rejected contact" in note and "8.00 mm" in note for note in estimate.notes)
    assert math.hypot(estimate.dx - error.dx, estimate.dy - error.dy) < 1e-4
    assert abs(_angle_error(obj, estimate, error)) < 1e-4


def test_wrong_face_normal_makes_its_contact_an_outlier():
    obj = objects.get("cuboid_40x60x200")
    error = PoseError(0.0075, 0.0125, math.radians(-20.0))
    points, normals, _ = _world_contacts(obj, side_surface_points(obj, CUBOID_4_FACES), error)
    contacts = [Contact(p, n) for p, n in zip(points, normals)]
    contacts[3] = Contact(points[3], normals[1], finger="little")  # on the +y end, says +x side
    estimate = estimate_pose_error(obj, IDENTITY, contacts)
    assert estimate.valid, estimate.reason
    assert estimate.rejected == (3,)
    assert estimate.dx == pytest.approx(error.dx, abs=1e-8)


def test_outlier_among_three_contacts_cannot_be_identified_and_invalidates_the_estimate():
    obj = objects.get("sphere_d72")
    error = PoseError(0.01, 0.0)
    points, normals, _ = _world_contacts(obj, side_surface_points(obj, SPHERE_4[:3]), error)
    points[1] += 0.020 * normals[1]
    estimate = estimate_pose_error(obj, IDENTITY, points)
    assert not estimate.valid
    assert "outlier threshold" in estimate.reason and "cannot tell which" in estimate.reason


def test_contact_on_the_top_face_is_ignored_with_a_note():
    obj = objects.get("cuboid_40x60x200")
    error = PoseError(0.0075, 0.0125, math.radians(-20.0))
    points_O = np.vstack([side_surface_points(obj, CUBOID_5), [0.005, -0.01, obj.height]])
    points, _, _ = _world_contacts(obj, points_O, error)
    estimate = estimate_pose_error(obj, IDENTITY, points)
    _assert_exact(obj, estimate, error)
    assert estimate.ignored == (5,)
    assert estimate.contacts_used == (0, 1, 2, 3, 4)
    assert any("top" in note for note in estimate.notes)


def test_two_stage_cuboid_angle_first_then_position_after_the_correction():
    obj = objects.get("cuboid_40x60x200")
    error = PoseError(0.010, -0.005, math.radians(25.0))
    # Stage 1: thumb against four fingers sees the angle but not the shift along the faces.
    points, _, _ = _world_contacts(obj, side_surface_points(obj, THUMB_VS_FINGERS), error, YAWED)
    first = estimate_pose_error(obj, YAWED, points, components="angle")
    assert first.valid, first.reason
    assert first.dtheta == pytest.approx(error.dtheta, abs=1e-8)
    assert len(first.undetermined) == 1 and "shift along" in first.undetermined[0]
    # exact: undetermined components are set to 0.0 (the null direction has dx, dy parts of
    # about 0.4 and 0.9, far above the 1e-6 that decides it)
    assert (first.dx, first.dy) == (0.0, 0.0)
    # The arm turns the hand by the angle; the second pre-grasp touches three faces.
    corrected = PoseError(error.dx, error.dy, 0.0)
    points, _, _ = _world_contacts(obj, side_surface_points(obj, CUBOID_5), corrected, YAWED)
    second = estimate_pose_error(obj, YAWED, points, components="position")
    _assert_exact(obj, second, corrected)
    assert second.dtheta == 0.0  # exact: the "position" stage reports the constant 0.0


def test_angle_stage_reports_a_determined_shift_too():
    obj = objects.get("cuboid_40x60x200")
    error = PoseError(0.010, -0.005, math.radians(25.0))
    points, _, _ = _world_contacts(obj, side_surface_points(obj, CUBOID_5), error)
    _assert_exact(obj, estimate_pose_error(obj, IDENTITY, points, components="angle"), error)


@pytest.mark.parametrize("kwargs, field", [
    ({"point": [0.0, 0.0]}, r"Contact\.point"),
    ({"point": [0.0, math.nan, 0.0]}, r"Contact\.point"),
    ({"point": "abc"}, r"Contact\.point"),
    ({"point": [0.0, 0.0, 0.0], "normal": [0.0, 0.0, 2.0]}, r"Contact\.normal .*unit length"),
    ({"point": [0.0, 0.0, 0.0], "normal": [0.0, math.inf, 0.0]}, r"Contact\.normal"),
    ({"point": [0.0, 0.0, 0.0], "finger": 3}, r"Contact\.finger"),
])
def test_malformed_contact_raises_naming_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        Contact(**kwargs)


@pytest.mark.parametrize("contacts, kwargs, field", [
    ([[0.0, 0.0], [0.0, 0.1, 0.0], [0.1, 0.0, 0.0]], {}, r"contacts\[0\]"),
    ([[0.0, 0.0, 0.0], [0.0, math.nan, 0.0], [0.1, 0.0, 0.0]], {}, r"contacts\[1\]"),
    (None, {}, r"contacts must be a sequence"),
    ([[0.0, 0.0, 0.0]] * 3, {"components": "both"}, r"components must be one of all, angle"),
    ([[0.0, 0.0, 0.0]] * 3, {"outlier_threshold": 0.0}, r"outlier_threshold must be .*> 0 m"),
    ([[0.0, 0.0, 0.0]] * 3, {"outlier_threshold": math.nan}, r"outlier_threshold"),
])
def test_malformed_estimation_input_raises_naming_the_field(contacts, kwargs, field):
    with pytest.raises(ValueError, match=field):
        estimate_pose_error(objects.get("sphere_d72"), IDENTITY, contacts, **kwargs)


def test_nominal_pose_must_be_a_rigid_transform():
    with pytest.raises(ValueError, match="X_WO_nominal must be a pydrake RigidTransform"):
        estimate_pose_error(objects.get("sphere_d72"), np.eye(4), [[0.0, 0.0, 0.0]] * 3)


def test_cramer_rao_bound_rejects_bad_sigma_and_points():
    obj = objects.get("sphere_d72")
    with pytest.raises(ValueError, match="sigma must be"):
        cramer_rao_bound(obj, IDENTITY, [[0.036, 0.0, 0.036]], -1.0)
    with pytest.raises(ValueError, match=r"points_world must be a finite \(N, 3\) array"):
        cramer_rao_bound(obj, IDENTITY, [0.036, 0.0, 0.036], 1e-3)


def test_default_threshold_is_3_mm_and_estimates_are_plain_data():
    # exact: a constant, and values passed through unchanged
    assert DEFAULT_OUTLIER_THRESHOLD == 0.003
    estimate = PoseErrorEstimate(0.001, 0.002, 0.0, 0.0, (0, 1, 2), (), True, "")
    assert estimate.as_pose_error() == PoseError(0.001, 0.002, 0.0)
