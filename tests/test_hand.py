"""The hand model: generated from hand.py, with the structure and numbers of models/hand/README."""

import math

import numpy as np
import pytest
from pydrake.multibody.tree import JointActuatorIndex

from adagrasp_drake.robot import hand
from adagrasp_drake.paths import models_dir


def test_shipped_hand_sdf_is_what_hand_py_generates():
    assert (models_dir() / "hand" / "hand.sdf").read_text() == hand.sdf()


def test_hand_has_20_joints_15_actuators_and_5_couplers(hand_plant):
    plant, _ = hand_plant
    revolute = [plant.get_joint(j) for j in plant.GetJointIndices()
                if plant.get_joint(j).type_name() == "revolute"]
    assert len(revolute) == 20
    assert plant.num_actuators() == 15
    assert plant.num_constraints() == 5
    actuated = {plant.get_joint_actuator(JointActuatorIndex(i)).joint().name()
                for i in range(plant.num_actuators())}
    assert not any(name.endswith("_distal") for name in actuated)


def test_joint_limits_match_the_dlr_hit_hand(hand_plant):
    plant, _ = hand_plant
    for finger in hand.FINGERS:
        abd, prox, mid, dist = (plant.GetJointByName(n) for n in hand.FingerNames(finger).joints)
        assert abd.position_lower_limits()[0] == pytest.approx(math.radians(-15))
        assert abd.position_upper_limits()[0] == pytest.approx(math.radians(15))
        assert prox.position_upper_limits()[0] == pytest.approx(math.radians(85))
        for joint in (mid, dist):
            assert joint.position_lower_limits()[0] == 0.0  # exact: the SDF's literal 0
            assert joint.position_upper_limits()[0] == pytest.approx(math.radians(65))


def test_hand_weighs_about_1_5_kg_with_finger_segment_masses(hand_plant):
    plant, context = hand_plant
    assert plant.CalcTotalMass(context) == pytest.approx(1.15 + 5 * 0.0703, abs=1e-9)
    tip = plant.GetBodyByName(hand.FingerNames("index").fingertip_body)
    assert tip.default_mass() == pytest.approx(0.0137)


def test_thumb_actuators_are_four_times_a_finger_and_rotor_inertia_is_reflected(hand_plant):
    plant, _ = hand_plant
    by_joint = {plant.get_joint_actuator(JointActuatorIndex(i)).joint().name():
                plant.get_joint_actuator(JointActuatorIndex(i)) for i in range(15)}
    for joint in ("abduction", "proximal", "middle"):
        thumb, index = by_joint[f"thumb_{joint}"], by_joint[f"index_{joint}"]
        assert thumb.effort_limit() == pytest.approx(4 * index.effort_limit())
        assert thumb.get_controller_gains().p == pytest.approx(4 * index.get_controller_gains().p)
    assert by_joint["index_proximal"].effort_limit() == pytest.approx(1.15)
    assert by_joint["index_middle"].effort_limit() == pytest.approx(0.6)
    reflected = (by_joint["ring_middle"].default_rotor_inertia()
                 * by_joint["ring_middle"].default_gear_ratio() ** 2)
    assert reflected == pytest.approx(1e-3)


def test_each_fingertip_body_has_one_collision_geometry_and_the_tip_frame(hand_plant):
    plant, _ = hand_plant
    for finger in hand.FINGERS:
        names = hand.FingerNames(finger)
        body = plant.GetBodyByName(names.fingertip_body)
        ids = plant.GetCollisionGeometriesForBody(body)
        assert len(ids) == 1
        assert plant.GetFrameByName(names.tip_frame).body().index() == body.index()


def test_thumb_opposes_the_fingers():
    """Flexing moves the thumb tip towards the palm side the fingers curl to, and vice versa."""
    from adagrasp_drake.robot.finger_kinematics import FINGER

    def tip(finger, q):
        return hand.FINGER_BASES[finger].multiply(FINGER.forward(q))

    thumb_open, thumb_closed = tip("thumb", [0, 0, 0]), tip("thumb", [0, 0.8, 0.6])
    index_open, index_closed = tip("index", [0, 0, 0]), tip("index", [0, 0.8, 0.6])
    assert thumb_closed[0] < thumb_open[0] - 0.05      # thumb moves towards -x_P
    assert index_closed[0] > index_open[0] + 0.05      # fingers move towards +x_P
    gap_open = np.linalg.norm(thumb_open - index_open)
    gap_closed = np.linalg.norm(thumb_closed - index_closed)
    assert gap_open > 0.10 and gap_closed < 0.08
