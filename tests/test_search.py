"""The search pose: the least motion that puts the contacts on the surface and keeps the object
clear of the paths where fingers met nothing, checked on hand-made cases and on random poses of
the planned grasps (observed kinematically along the planned approach lines)."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform

from adagrasp_drake import objects
from adagrasp_drake.grasp.kinematic_grasp import GraspSimulator
from adagrasp_drake.grasp.planning import planned_grasp
from adagrasp_drake.objects.pose import PoseError
from adagrasp_drake.robot import hand
from adagrasp_drake.sensing.estimation import estimate_pose_error
from adagrasp_drake.sensing.search import CLEARANCE, SweptPath, observe_lines, search_pose

OVERTRAVEL = 0.030


def _in_object(obj, error: PoseError, points) -> np.ndarray:
    """Signed distances (m) of N_c ``points`` from ``obj`` moved by ``error``."""
    return np.atleast_1d(obj.signed_distance(
        error.transform().inverse().multiply(np.reshape(points, (-1, 3)).T).T))


def observe(obj, plan, true: PoseError):
    """The evidence of a pre-grasp along the planned lines, the object moved by ``true``."""
    lines = GraspSimulator(obj, plan, overtravel=OVERTRAVEL).lines
    return observe_lines(obj, lines, plan.finger_names, true, OVERTRAVEL, hand.FINGERTIP_RADIUS)


def test_one_contact_and_a_miss_on_a_sphere_place_it_on_the_contact_and_off_the_path():
    obj = objects.get("sphere_d50")
    centre = np.asarray(obj.p_OCm)
    contact = centre + [-0.020, 0.0, 0.0]  # 5 mm inside the nominal surface
    alone = search_pose(obj, contact[None], (), turn=False)
    # Alone, the contact says the least: the sphere moved 5 mm right, along the contact normal.
    assert (alone.error.dx, alone.error.dy) == pytest.approx((0.005, 0.0), abs=3e-4)
    # A fingertip (radius 8 mm) that came from the right to 30 mm from the centre and met
    # nothing rules that out: the sphere sits on the contact and clear of the path.
    path = SweptPath(centre + [0.080, 0.0, 0.0], centre + [0.030, 0.0, 0.0], 0.008)
    found = search_pose(obj, contact[None], (path,), turn=False)
    assert _in_object(obj, found.error, contact)[0] == pytest.approx(0.0, abs=3e-4)
    assert np.min(_in_object(obj, found.error, path.samples())) >= 0.008 + CLEARANCE - 3e-4
    assert found.contact_rms < 3e-4 and found.intrusion < 3e-4
    assert math.hypot(found.error.dx - 0.005, found.error.dy) > 0.005


def test_without_misses_the_search_moves_least_along_what_the_contacts_leave_open():
    obj = objects.get("cuboid_50x50x100")
    # Two contacts on the -x face, 3 mm inside it: dx is seen, dy and the turn are not.
    points = np.array([[-0.022, -0.010, 0.05], [-0.022, 0.010, 0.05]])
    found = search_pose(obj, points, (), turn=True)
    assert found.error.dx == pytest.approx(0.003, abs=3e-4)
    assert abs(found.error.dy) < 5e-4 and abs(found.error.dtheta) < math.radians(0.5)


@pytest.mark.parametrize("name", ["cylinder_d30_h100", "cuboid_50x50x100"])
def test_on_random_poses_the_refused_contacts_lead_the_search_towards_the_true_pose(name):
    """Poses drawn at random (shift 5-20 mm in any direction, turns within ±20°) until six give
    contacts the estimator refuses; the search pose must agree with the evidence and bring the
    believed pose closer to the truth than staying put, by half on average."""
    obj, plan = objects.get(name), planned_grasp(name)
    rng = np.random.default_rng(11)
    residual, before = [], []
    for _ in range(2000):  # the Φ30 cylinder's estimate is refused on about 1 % of them
        length, angle = rng.uniform(0.005, 0.020), rng.uniform(0.0, 2 * math.pi)
        turn = 0.0 if obj.rotating else math.radians(rng.uniform(-20.0, 20.0))
        true = PoseError(length * math.cos(angle), length * math.sin(angle), turn)
        points, paths = observe(obj, plan, true)
        estimate = estimate_pose_error(obj, RigidTransform(), points,
                                       components="all" if obj.rotating else "angle")
        if not len(points) or estimate.valid:
            continue
        found = search_pose(obj, points, paths, turn=True)
        assert found.contact_rms < 1e-3 and found.intrusion < 1e-3
        residual.append(math.hypot(found.error.dx - true.dx, found.error.dy - true.dy))
        before.append(true.shift)
        if len(residual) == 6:
            break
    assert len(residual) == 6
    assert sum(r < b for r, b in zip(residual, before)) >= 5
    assert np.mean(residual) < 0.5 * np.mean(before)


def test_bad_input_is_rejected_naming_the_field():
    obj = objects.get("sphere_d50")
    with pytest.raises(ValueError, match="SweptPath.radius"):
        SweptPath([0, 0, 0], [0, 0, 0.01], 0.0)
    with pytest.raises(ValueError, match="SweptPath.start"):
        SweptPath([0, 0, math.nan], [0, 0, 0.01], 0.008)
    with pytest.raises(ValueError, match="at least one contact or swept path"):
        search_pose(obj, np.zeros((0, 3)), (), turn=False)
    with pytest.raises(ValueError, match="finite"):
        search_pose(obj, [[0.0, math.inf, 0.0]], (), turn=False)
