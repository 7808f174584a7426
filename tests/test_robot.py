"""Gravity feed-forward, desired-state vectors and arm inverse kinematics."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import DiagramBuilder

from adagrasp_drake.robot.arm_ik import ArmIKError, palm_over_object, solve_palm_pose
from adagrasp_drake.sim.actuation import desired_state, gravity_feedforward_matrix, held_joints_map
from adagrasp_drake.sim.scene import SceneConfig, add_scene
from adagrasp_drake.robot.joints import actuated_joint_names, finger_joint_names


@pytest.fixture(scope="module")
def scene():
    return add_scene(DiagramBuilder(), SceneConfig(object="sphere_d72"))


def test_feedforward_gives_each_master_its_coupled_followers_load(scene):
    plant = scene.plant
    P = gravity_feedforward_matrix(plant)
    assert P.shape == (22, plant.num_velocities())
    row = {plant.get_joint_actuator(i).joint().name():
           int(plant.get_joint_actuator(i).input_start())
           for i in plant.GetJointActuatorIndices()}
    middle = plant.GetJointByName("ring_middle").velocity_start()
    distal = plant.GetJointByName("ring_distal").velocity_start()
    # exact: P holds the 0s and 1s gravity_feedforward_matrix assigns
    assert P[row["ring_middle"], middle] == 1.0 and P[row["ring_middle"], distal] == 1.0
    assert P[row["ring_proximal"]].sum() == 1.0
    assert P[row["arm_joint_4"], plant.GetJointByName("arm_joint_4").velocity_start()] == 1.0
    # No actuator takes any of the free object's generalized forces.
    assert P.sum() == 22 + 5


def test_desired_state_follows_the_ports_joint_order_and_rejects_unknown_joints(scene):
    plant = scene.plant
    names = actuated_joint_names(plant, scene.hand)
    assert sorted(names) == sorted(finger_joint_names())
    q = {n: 0.01 * i for i, n in enumerate(names)}
    x = desired_state(plant, scene.hand, q)
    assert x.shape == (30,) and x[:15] == pytest.approx([0.01 * i for i in range(15)])
    assert not x[15:].any()
    with pytest.raises(ValueError, match="missing"):
        desired_state(plant, scene.hand, {names[0]: 0.0})
    with pytest.raises(ValueError, match="thumb_distal"):
        desired_state(plant, scene.hand, dict(q, thumb_distal=0.0))


def test_held_joints_keep_their_angle_and_zero_speed_and_the_others_pass(scene):
    plant = scene.plant
    names = actuated_joint_names(plant, scene.hand)
    D, y0 = held_joints_map(plant, scene.hand, {"ring_proximal": 0.03, "ring_middle": 0.04})
    commanded = np.arange(1.0, 31.0)
    # exact: D is diagonal with 0s and 1s, y0 0 or the held angle: every sum has one non-zero term
    out = D @ commanded + y0
    n = len(names)
    for i, name in enumerate(names):
        if name in ("ring_proximal", "ring_middle"):
            assert out[i] == {"ring_proximal": 0.03, "ring_middle": 0.04}[name]
            assert out[n + i] == 0.0
        else:
            assert out[i] == commanded[i] and out[n + i] == commanded[n + i]
    D, y0 = held_joints_map(plant, scene.hand, {})
    assert np.array_equal(D, np.eye(2 * n)) and not y0.any()
    with pytest.raises(ValueError, match="ring_distal"):
        held_joints_map(plant, scene.hand, {"ring_distal": 0.0})


def test_arm_ik_puts_the_palm_at_the_requested_pose(scene):
    plant = scene.plant
    context = plant.CreateDefaultContext()
    X_WP = palm_over_object(scene.X_WO_nominal, scene.object_model.height)
    q = solve_palm_pose(plant, context, X_WP)
    for name, value in q.items():
        plant.GetJointByName(name).set_angle(context, value)
    X = plant.GetFrameByName("palm_flange").CalcPoseInWorld(context)
    assert np.linalg.norm(X.translation() - X_WP.translation()) < 2e-5
    assert X.rotation().InvertAndCompose(X_WP.rotation()).ToAngleAxis().angle() < 1.5e-4


def test_arm_ik_reports_a_pose_out_of_reach(scene):
    plant = scene.plant
    far = RigidTransform(RotationMatrix.MakeXRotation(np.pi), [2.5, 0.0, 0.3])
    with pytest.raises(ArmIKError, match="no arm configuration"):
        solve_palm_pose(plant, plant.CreateDefaultContext(), far)
