"""Pose-error estimation from contact points: too few contacts, outliers, top-face contacts, the
two stages' components, malformed input."""

import math

import numpy as np
import pytest

from adagrasp_drake import objects
from adagrasp_drake.objects.pose import PoseError
from adagrasp_drake.sim.trial import estimate_json
from adagrasp_drake.sensing.estimation import (
    DEFAULT_OUTLIER_THRESHOLD,
    Contact,
    PoseErrorEstimate,
    estimate_pose_error,
    side_surface_points,
)
from estimation_cases import (
    CONE_3,
    CUBOID_4_FACES,
    CUBOID_5,
    CYLINDER_4,
    FRUSTUM_4,
    IDENTITY,
    PRISM_5,
    PRISM_6,
    SPHERE_4,
    THUMB_VS_FINGERS,
    YAWED,
    angle_error,
    assert_exact,
    world_contacts,
)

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
    points, normals, _ = world_contacts(obj, side_surface_points(obj, layout), error, X_WO_nominal)
    contacts = [Contact(p, n) for p, n in zip(points, normals)] if with_normals else points
    estimate = estimate_pose_error(obj, X_WO_nominal, contacts)
    assert_exact(obj, estimate, error)
    assert estimate.contacts_used == tuple(range(len(layout)))
    assert estimate.rejected == () and estimate.undetermined == ()


def test_two_contacts_are_refused_with_zero_numbers():
    obj = objects.get("sphere_d72")
    points, _, _ = world_contacts(obj, side_surface_points(obj, SPHERE_4[:2]), PoseError(0.01, 0.0))
    estimate = estimate_pose_error(obj, IDENTITY, points)
    assert not estimate.valid
    assert "at least 3 contacts, got 2" in estimate.reason
    numbers = (estimate.dx, estimate.dy, estimate.dtheta, estimate.residual_rms)
    assert numbers == (0.0, 0.0, 0.0, 0.0)  # exact: a refusal sets the constants 0.0
    assert estimate.as_pose_error() == PoseError(0.0, 0.0, 0.0)


def test_two_contacts_need_normals_and_a_polygon_needs_three():
    cuboid = objects.get("cuboid_40x60x200")
    points, normals, _ = world_contacts(cuboid, side_surface_points(cuboid, CUBOID_5[:2]),
                                         PoseError(0.01, 0.0))
    estimate = estimate_pose_error(cuboid, IDENTITY, [Contact(p, n) for p, n in zip(points,
                                                                                    normals)])
    assert not estimate.valid and "at least 3 contacts, got 2" in estimate.reason


@pytest.mark.parametrize("name, layout, error, moved", [
    ("sphere_d72", SPHERE_4, PoseError(0.015, -0.010), 2),
    ("cuboid_40x60x200", CUBOID_5, PoseError(0.0075, 0.0125, math.radians(-20.0)), 2),
    ("prism_s50_h120", PRISM_6, PoseError(0.010, -0.020, math.radians(50.0)), 0),
], ids=["sphere", "cuboid", "prism"])
def test_contact_8_mm_off_the_surface_is_rejected_and_the_rest_fit_exactly(name, layout, error,
                                                                           moved):
    obj = objects.get(name)
    points, normals, _ = world_contacts(obj, side_surface_points(obj, layout), error, YAWED)
    points[moved] += 0.008 * normals[moved]
    estimate = estimate_pose_error(obj, YAWED, points)
    assert estimate.valid, estimate.reason
    assert estimate.rejected == (moved,)
    assert moved not in estimate.contacts_used
    assert any("rejected contact" in note and "8.00 mm" in note for note in estimate.notes)
    assert math.hypot(estimate.dx - error.dx, estimate.dy - error.dy) < 1e-4
    assert abs(angle_error(obj, estimate, error)) < 1e-4


def test_outlier_among_three_contacts_cannot_be_identified_and_invalidates_the_estimate():
    obj = objects.get("sphere_d72")
    error = PoseError(0.01, 0.0)
    points, normals, _ = world_contacts(obj, side_surface_points(obj, SPHERE_4[:3]), error)
    points[1] += 0.020 * normals[1]
    estimate = estimate_pose_error(obj, IDENTITY, points)
    assert not estimate.valid
    assert "outlier threshold" in estimate.reason and "cannot tell which" in estimate.reason


def test_contact_on_the_top_face_is_ignored_with_a_note():
    obj = objects.get("cuboid_40x60x200")
    error = PoseError(0.0075, 0.0125, math.radians(-20.0))
    points_O = np.vstack([side_surface_points(obj, CUBOID_5), [0.005, -0.01, obj.height]])
    points, _, _ = world_contacts(obj, points_O, error)
    estimate = estimate_pose_error(obj, IDENTITY, points)
    assert_exact(obj, estimate, error)
    assert estimate.ignored == (5,)
    assert estimate.contacts_used == (0, 1, 2, 3, 4)
    assert any("top" in note for note in estimate.notes)


def test_two_stage_cuboid_angle_first_then_position_after_the_correction():
    obj = objects.get("cuboid_40x60x200")
    error = PoseError(0.010, -0.005, math.radians(25.0))
    # Stage 1: thumb against four fingers sees the angle but not the shift along the faces.
    points, _, _ = world_contacts(obj, side_surface_points(obj, THUMB_VS_FINGERS), error, YAWED)
    first = estimate_pose_error(obj, YAWED, points, components="angle")
    assert first.valid, first.reason
    assert first.dtheta == pytest.approx(error.dtheta, abs=1e-8)
    assert len(first.undetermined) == 1 and "shift along" in first.undetermined[0]
    # exact: undetermined components are set to 0.0 (the null direction has dx, dy parts of
    # about 0.4 and 0.9, far above the 1e-6 that decides it)
    assert (first.dx, first.dy) == (0.0, 0.0)
    assert first.unseen == ("dx", "dy")
    # ... and a trial reports them as unknown, not as an estimated zero shift.
    reported = estimate_json(first)
    assert reported["dx_mm"] is None and reported["dy_mm"] is None
    assert reported["dtheta_deg"] == pytest.approx(25.0, abs=1e-3)
    # The arm turns the hand by the angle; the second pre-grasp touches three faces.
    corrected = PoseError(error.dx, error.dy, 0.0)
    points, _, _ = world_contacts(obj, side_surface_points(obj, CUBOID_5), corrected, YAWED)
    second = estimate_pose_error(obj, YAWED, points, components="position")
    assert_exact(obj, second, corrected)
    assert second.dtheta == 0.0  # exact: the "position" stage reports the constant 0.0
    assert second.unseen == ()
    assert None not in estimate_json(second).values()


def test_angle_stage_reports_a_determined_shift_too():
    obj = objects.get("cuboid_40x60x200")
    error = PoseError(0.010, -0.005, math.radians(25.0))
    points, _, _ = world_contacts(obj, side_surface_points(obj, CUBOID_5), error)
    assert_exact(obj, estimate_pose_error(obj, IDENTITY, points, components="angle"), error)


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


def test_default_threshold_is_3_mm_and_estimates_are_plain_data():
    # exact: a constant, and values passed through unchanged
    assert DEFAULT_OUTLIER_THRESHOLD == 0.003
    estimate = PoseErrorEstimate(0.001, 0.002, 0.0, 0.0, (0, 1, 2), (), True, "")
    assert estimate.as_pose_error() == PoseError(0.001, 0.002, 0.0)
