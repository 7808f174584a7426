"""The messages between the grasp diagram's systems: their "nothing asked" values, their checks
and the phases' fixed numbering."""

import numpy as np
import pytest

from adagrasp_drake.control.finger_control import FingerCommand
from adagrasp_drake.control.messages import (
    NO_ESTIMATE, ArmGoal, EstimateRequest, HandCommand, Phase)
from adagrasp_drake.objects.pose import PoseError
from adagrasp_drake.robot import hand
from adagrasp_drake.robot.joints import ARM_JOINTS


def test_the_default_messages_ask_for_nothing():
    assert all(HandCommand()[f].mode == "idle" for f in hand.FINGERS)
    goal = ArmGoal()
    assert goal.goal_id == 0 and goal.waypoints.shape == (0, len(ARM_JOINTS))
    assert EstimateRequest() == EstimateRequest(0, "all", PoseError())
    assert not NO_ESTIMATE.valid and NO_ESTIMATE.reason == "no estimate"
    assert (NO_ESTIMATE.dx, NO_ESTIMATE.dy, NO_ESTIMATE.dtheta, NO_ESTIMATE.residual_rms) == (
        0.0, 0.0, 0.0, 0.0)


def test_hand_command_replace_changes_only_the_named_fingers():
    reach = FingerCommand(mode="reach")
    command = HandCommand().replace(index=reach)
    assert command["index"] is reach
    assert all(command[f].mode == "idle" for f in hand.FINGERS if f != "index")


def test_bad_messages_are_rejected():
    with pytest.raises(ValueError, match="unknown fingers"):
        HandCommand({"pinky": FingerCommand()})
    with pytest.raises(ValueError, match="FingerCommand"):
        HandCommand({"index": "reach"})
    with pytest.raises(ValueError, match="waypoints"):
        ArmGoal(1, np.full((2, len(ARM_JOINTS)), np.nan))
    with pytest.raises(ValueError, match="waypoints"):
        ArmGoal(1, np.zeros((2, len(ARM_JOINTS) - 1)))
    with pytest.raises(ValueError, match="components must be one of all, angle, position"):
        EstimateRequest(1, "height")


def test_phase_numbers_are_the_logged_order_and_round_trip():
    assert [p.value for p in Phase] == [
        "approach", "pregrasp", "estimate", "retract", "arm_compensation", "finger_compensation",
        "grasp", "lift", "hold", "shake", "success", "failed"]
    assert [p.index for p in Phase] == list(range(len(Phase)))
    assert all(Phase.at(p.index) is p for p in Phase)
    for index in (-1, len(Phase)):
        with pytest.raises(IndexError, match="phase index"):
            Phase.at(index)
