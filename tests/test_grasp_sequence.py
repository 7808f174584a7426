"""The grasp sequence: every transition and timeout of the pure state machine ``advance``.

The exact comparisons of floats here are of values the sequence copies: time stamps from its
input ``t``, the arm's joints and commanded tips, the estimate as ``compensated`` and in the
estimator request, and the fakes' constants (see ``grasp_sequences``).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from adagrasp_drake.control.finger_control import CONTACT, FREE, GRASP, MISSED
from adagrasp_drake.control.grasp_sequence import (
    ARRIVED, BLOCKED_LAG, DROP_TIME, SHAKE_SPEED, Strategy)
from adagrasp_drake.control.messages import NO_ESTIMATE, EstimateRequest, Phase
from adagrasp_drake.objects.pose import PoseError
from adagrasp_drake.robot import hand
from grasp_sequences import (
    SPHERE, BLOCK, OPTIONS, PLANNED, REPLANNED, PROBE, FakeActions, Q_START, X_PREGRASP,
    X_STOPPED, APPROACH, states, contacts, tips, estimate, ALL_CONTACT, ALL_GRASP, HOLDING,
    Run, action_of, SPHERE_NONE, SPHERE_FINGERS, SPHERE_ARM, BLOCK_NONE, BLOCK_FINGERS,
    BLOCK_ARM)


def test_chosen_errors_hit_each_of_the_three_actions():
    # the zero errors give "none" exactly: a shift of 0.0 is <= an eps1 of 0.0 (both rules)
    assert action_of(SPHERE, SPHERE_NONE.as_pose_error(), True) == "none"
    assert action_of(SPHERE, SPHERE_FINGERS.as_pose_error(), True) == "fingers"
    assert action_of(SPHERE, SPHERE_ARM.as_pose_error(), True) == "arm"
    assert action_of(BLOCK, BLOCK_NONE.as_pose_error(), False) == "none"
    assert action_of(BLOCK, BLOCK_FINGERS.as_pose_error(), False) == "fingers"
    assert action_of(BLOCK, BLOCK_ARM.as_pose_error(), False) == "arm"


# ----------------------------------------------------------------------------- initial memory

def test_initial_memory_requests_the_approach_motion_with_the_planned_lines():
    run = Run()
    m = run.memory
    assert m.phase is Phase.APPROACH and m.phase_start == 0.0 and not m.done
    assert m.arm_goal.goal_id == 1
    np.testing.assert_array_equal(m.arm_goal.waypoints, APPROACH.waypoints)
    assert m.arm_goal.min_duration == APPROACH.duration
    assert m.lines == PLANNED
    assert m.X_WP is X_PREGRASP
    assert m.request == EstimateRequest()
    assert m.log == ()


def test_strategy_named_rejects_unknown_names():
    assert Strategy.named("adaptive") == Strategy(coordinated=True, adaptive=True)
    assert Strategy.named("force_coordination") == Strategy(coordinated=True, adaptive=False)
    assert Strategy.named("impedance") == Strategy(coordinated=False, adaptive=False)
    with pytest.raises(ValueError, match="strategy must be one of"):
        Strategy.named("greedy")


# ----------------------------------------------------------------------------- approach

def test_approach_enters_pregrasp_when_the_requested_goal_is_served_done_and_at_rest():
    run = Run()
    m = run.step(1.0, arm_goal_id=1, arm_done=True, arm_v=np.full(7, 0.01))
    assert m.phase is Phase.PREGRASP and m.phase_start == 1.0
    assert m.hand_command.mode == "reach" and m.hand_command.lines == PLANNED
    assert m.hand_command.probe == "" and not m.probing
    assert m.log == ((Phase.APPROACH, 0.0, 1.0),)


def test_approach_waits_while_the_arm_motion_is_not_done():
    run = Run()
    assert run.step(1.0, arm_goal_id=1, arm_done=False).phase is Phase.APPROACH


def test_approach_ignores_done_flag_of_an_older_goal():
    run = Run()
    assert run.step(1.0, arm_goal_id=0, arm_done=True).phase is Phase.APPROACH


def test_approach_waits_until_the_arm_is_at_rest():
    run = Run()
    v = np.zeros(7)
    v[4] = -0.05
    assert run.step(1.0, arm_goal_id=1, arm_done=True, arm_v=v).phase is Phase.APPROACH
    v[4] = -0.019
    assert run.step(1.1, arm_goal_id=1, arm_done=True, arm_v=v).phase is Phase.PREGRASP


def test_approach_timeout_fails_with_approach_timeout():
    run = Run()
    limit = OPTIONS.approach_timeout_s
    assert run.step(limit - 0.01).phase is Phase.APPROACH
    m = run.step(limit + 0.01)
    assert m.phase is Phase.FAILED and m.outcome == "approach_timeout" and m.done


def test_touch_during_approach_stops_the_arm_where_it_is():
    run = Run()
    m = run.step(0.8, contact=contacts("index"))
    assert m.phase is Phase.APPROACH and m.stopped and m.phase_start == 0.0
    (q,), = [run.actions.holds]
    np.testing.assert_array_equal(q, Q_START)
    assert m.arm_goal.goal_id == 2
    np.testing.assert_array_equal(m.arm_goal.waypoints, Q_START.reshape(1, -1))
    assert m.X_WP is X_STOPPED
    assert "index touched the object during the approach at t = 0.80 s" in m.notes[-1]
    assert m.log == ()


def test_touch_during_approach_stops_the_arm_only_once():
    run = Run()
    run.step(0.8, contact=contacts("index"))
    m = run.step(0.9, contact=contacts("index", "thumb"))
    assert len(run.actions.holds) == 1 and m.arm_goal.goal_id == 2 and len(m.notes) == 1


def test_stopped_approach_waits_for_the_stop_goal_then_pregrasps():
    run = Run()
    run.step(0.8, contact=contacts("index"))
    assert run.step(0.9, contact=contacts("index"), arm_goal_id=1,
                    arm_done=True).phase is Phase.APPROACH  # the approach goal: superseded
    m = run.step(1.0, contact=contacts("index"), arm_goal_id=2, arm_done=True)
    assert m.phase is Phase.PREGRASP and m.hand_command.mode == "reach"


def test_approach_enters_pregrasp_probing_for_adaptive_with_a_probe_finger():
    run = Run("adaptive", actions=FakeActions(rotating=False, probe=PROBE))
    m = run.to_pregrasp()
    assert m.probing and m.hand_command.probe == "reach"
    assert m.hand_command.lines == PLANNED


@pytest.mark.parametrize("strategy", ["force_coordination", "impedance"])
def test_approach_enters_pregrasp_without_probe_for_non_adaptive(strategy):
    run = Run(strategy, actions=FakeActions(rotating=False, probe=PROBE))
    m = run.to_pregrasp()
    assert not m.probing and m.hand_command.probe == ""


# ----------------------------------------------------------------------------- pregrasp

def test_pregrasp_waits_while_a_planned_finger_is_still_free():
    run = Run()
    run.to_pregrasp()
    s = states(thumb=CONTACT, index=CONTACT, middle=FREE)
    run.step(2.0, s=s)
    assert run.step(4.0, s=s).phase is Phase.PREGRASP


def test_pregrasp_completes_only_after_states_unchanged_for_settle_s():
    run = Run("force_coordination")
    run.to_pregrasp()
    settle = OPTIONS.settle_s
    s1 = states(thumb=CONTACT, index=MISSED, middle=CONTACT)
    run.step(2.0, s=s1)
    assert run.step(2.0 + 0.5 * settle, s=s1).phase is Phase.PREGRASP
    s2 = states(thumb=CONTACT, index=CONTACT, middle=CONTACT)  # index changed: timer restarts
    run.step(2.0 + settle + 0.02, s=s2)
    assert run.step(2.0 + settle + 0.04, s=s2).phase is Phase.PREGRASP
    m = run.step(2.0 + 2 * settle + 0.05, s=s2)
    assert m.phase is Phase.GRASP


def test_pregrasp_ignores_unplanned_fingers():
    actions = FakeActions(planned=(PLANNED[0], PLANNED[1], None))
    run = Run("force_coordination", actions=actions)
    run.to_pregrasp()
    # middle (no line), ring, little (not grasp fingers) stay FREE
    m = run.settle(2.0, s=states(thumb=CONTACT, index=MISSED))
    assert m.phase is Phase.GRASP


@pytest.mark.parametrize("rotating, components", [(True, "all"), (False, "angle")])
def test_pregrasp_adaptive_first_requests_all_components_or_the_angle_with_a_new_id(
        rotating, components):
    run = Run("adaptive", rotating=rotating)
    run.to_pregrasp()
    m = run.settle(2.0)
    assert m.phase is Phase.ESTIMATE
    assert m.request == EstimateRequest(1, components, PoseError())


def test_pregrasp_adaptive_non_rotating_after_arm_move_requests_position_with_compensation():
    run = Run("adaptive", rotating=False)
    run.to_estimate(2.0)
    run.answer(2.3, BLOCK_ARM)
    assert run.memory.phase is Phase.RETRACT
    run.step(2.5, p=run.at_open())
    assert run.memory.phase is Phase.ARM_COMPENSATION
    run.step(4.0, **run.arm_settled())
    assert run.memory.phase is Phase.PREGRASP
    m = run.settle(4.5)
    assert m.phase is Phase.ESTIMATE
    assert m.request == EstimateRequest(2, "position", PoseError(0.0, 0.0, BLOCK_ARM.dtheta))


def test_pregrasp_force_coordination_goes_straight_to_grasp():
    run = Run("force_coordination")
    run.to_pregrasp()
    m = run.settle(2.0)
    assert m.phase is Phase.GRASP
    assert m.hand_command.mode == "grasp" and m.hand_command.grasp is True
    assert m.hand_command.lines == PLANNED
    assert m.request.request_id == 0  # no estimate asked for


def test_pregrasp_all_missed_fails_with_no_contact():
    run = Run("force_coordination")
    run.to_pregrasp()
    m = run.settle(2.0, s=states(thumb=MISSED, index=MISSED, middle=MISSED))
    assert m.phase is Phase.FAILED and m.outcome == "no_contact"


def test_pregrasp_timeout_without_contact_fails_with_no_contact():
    run = Run("adaptive")
    run.to_pregrasp(1.0)
    limit = 1.0 + OPTIONS.pregrasp_timeout_s
    assert run.step(limit - 0.01).phase is Phase.PREGRASP
    m = run.step(limit + 0.01)
    assert m.phase is Phase.FAILED and m.outcome == "no_contact"
    assert "(timeout)" in m.notes[-1]


def test_pregrasp_timeout_with_some_contact_goes_on_with_a_note():
    run = Run("force_coordination")
    run.to_pregrasp(1.0)
    m = run.step(1.0 + OPTIONS.pregrasp_timeout_s + 0.01, s=states(thumb=CONTACT))
    assert m.phase is Phase.GRASP
    assert "pregrasp timed out" in m.notes


def test_impedance_pregrasp_waits_while_the_commanded_tips_move():
    run = Run("impedance")
    run.to_pregrasp(1.0)
    # state functions are irrelevant under impedance; moving tips are not done
    for k in range(40):
        m = run.step(2.0 + 0.01 * k, s=ALL_CONTACT, p=run.at_starts() + 4e-5 * k)
    assert m.phase is Phase.PREGRASP


def test_impedance_pregrasp_ends_when_the_tips_stop_short_of_their_targets():
    run = Run("impedance")
    run.to_pregrasp(1.0)
    run.step(2.0, p=run.at_starts())
    assert run.step(2.0 + 0.5 * OPTIONS.settle_s, p=run.at_starts()).phase is Phase.PREGRASP
    assert run.step(2.0 + OPTIONS.settle_s + 0.01, p=run.at_starts()).phase is Phase.GRASP


def test_impedance_pregrasp_ends_when_commanded_tips_reach_line_ends():
    run = Run("impedance")
    run.to_pregrasp(1.0)
    run.step(2.0, s=ALL_CONTACT, p=run.at_starts() + 1e-3)
    run.step(3.0, p=run.at_ends())
    assert run.step(3.0 + 0.5 * OPTIONS.settle_s, p=run.at_ends()).phase is Phase.PREGRASP
    m = run.step(3.0 + OPTIONS.settle_s + 0.05, p=run.at_ends())
    assert m.phase is Phase.GRASP and m.hand_command.mode == "grasp" and m.hand_command.grasp


def test_impedance_pregrasp_timeout_goes_to_grasp_even_without_contact():
    run = Run("impedance")
    run.to_pregrasp(1.0)
    m = run.step(1.0 + OPTIONS.pregrasp_timeout_s + 0.01)
    assert m.phase is Phase.GRASP and "pregrasp timed out" in m.notes


# ----------------------------------------------------------------------------- estimate

def test_estimate_waits_until_the_request_is_served():
    run = Run()
    run.to_estimate()
    assert run.memory.request.request_id == 1
    m = run.step(2.2, served=0, est=SPHERE_ARM)  # an older answer
    assert m.phase is Phase.ESTIMATE


def test_estimate_none_grasps():
    run = Run()
    run.to_estimate()
    m = run.answer(2.3, SPHERE_NONE)
    assert m.phase is Phase.GRASP
    assert m.decisions == ("none",) and m.estimates == (SPHERE_NONE,)
    assert m.hand_command.mode == "grasp" and m.hand_command.grasp
    assert m.compensations == ()


def test_estimate_fingers_takes_the_replanned_lines_at_once_and_retracts_on_the_old_ones():
    run = Run()
    run.to_estimate()
    m = run.answer(2.3, SPHERE_FINGERS)
    assert m.phase is Phase.RETRACT and m.next_phase is Phase.FINGER_COMPENSATION
    assert m.lines == REPLANNED and not m.probing
    assert not hasattr(m, "pending_lines")
    assert m.hand_command.mode == "retract" and m.hand_command.lines == PLANNED
    assert m.hand_command.probe == ""
    assert m.decisions == ("fingers",) and m.compensations == ("finger",)
    # exact: relative to no compensation yet, cos(0) = 1 and sin(0) = 0 leave the error as is
    assert run.actions.residuals == [SPHERE_FINGERS.as_pose_error()]
    assert m.arm_moves == 0 and run.actions.moves == []


def test_finger_compensation_retracts_to_the_open_hand_then_reaches_on_the_replanned_lines():
    run = Run()
    run.to_estimate()
    run.answer(2.3, SPHERE_FINGERS)
    # neither at the lines' ends, nor at the old or the new starts is the hand open
    for t, p in [(2.4, tips(run.actions.line_end_tips(PLANNED))), (2.5, run.at_starts(PLANNED)),
                 (2.6, run.at_starts(REPLANNED))]:
        m = run.step(t, p=p)
        assert m.phase is Phase.RETRACT and m.phase_start == 2.3
        assert m.hand_command.mode == "retract" and m.hand_command.lines == PLANNED
    m = run.step(2.7, p=run.at_open())
    assert m.phase is Phase.FINGER_COMPENSATION and m.phase_start == 2.7
    assert m.log[-1] == (Phase.RETRACT, 2.3, 2.7)
    assert m.hand_command.mode == "reach" and m.hand_command.lines == REPLANNED
    assert m.lines == REPLANNED
    m = run.settle(3.0)
    assert m.phase is Phase.GRASP  # no second estimate after a finger compensation
    assert m.hand_command.lines == REPLANNED and m.request.request_id == 1


def test_finger_compensation_timeout_without_contact_fails_with_no_contact():
    run = Run()
    run.to_estimate()
    run.answer(2.3, SPHERE_FINGERS)
    run.step(2.7, p=run.at_open())
    assert run.memory.phase is Phase.FINGER_COMPENSATION
    assert run.step(2.7 + OPTIONS.pregrasp_timeout_s - 0.01).phase is Phase.FINGER_COMPENSATION
    m = run.step(2.7 + OPTIONS.pregrasp_timeout_s + 0.01)
    assert m.phase is Phase.FAILED and m.outcome == "no_contact"


def test_finger_compensation_with_fewer_than_two_reachable_lines_fails():
    actions = FakeActions(replanned=(REPLANNED[0], None, None))
    run = Run(actions=actions)
    run.to_estimate()
    m = run.answer(2.3, SPHERE_FINGERS)
    assert m.phase is Phase.FAILED and m.outcome == "no_reachable_targets"


def test_finger_compensation_leaves_a_finger_without_a_replanned_line_out_of_reach_and_grasp():
    replanned = (REPLANNED[0], REPLANNED[1], None)
    run = Run(actions=FakeActions(replanned=replanned))
    run.to_estimate()
    m = run.answer(2.3, SPHERE_FINGERS)
    assert m.phase is Phase.RETRACT and m.lines == replanned
    assert m.hand_command.lines == PLANNED  # middle retracts with the others
    m = run.step(2.7, p=run.at_open(PLANNED))
    assert m.phase is Phase.FINGER_COMPENSATION and m.hand_command.lines == replanned
    m = run.settle(3.0, s=states(thumb=CONTACT, index=CONTACT))  # middle not waited for
    assert m.phase is Phase.GRASP and m.hand_command.lines == replanned


def test_finger_compensation_retract_waits_for_a_finger_that_lost_its_line():
    run = Run(actions=FakeActions(replanned=(REPLANNED[0], REPLANNED[1], None)))
    run.to_estimate()
    run.answer(2.3, SPHERE_FINGERS)
    middle_away = run.at_open(PLANNED).reshape(-1, 3)
    middle_away[hand.FINGERS.index("middle")] = PLANNED[2].end  # still at its old contact
    assert run.step(2.5, p=middle_away.ravel()).phase is Phase.RETRACT
    assert run.step(2.7, p=run.at_open(PLANNED)).phase is Phase.FINGER_COMPENSATION


def test_estimate_arm_retracts_then_moves_the_palm_with_the_estimate():
    run = Run()
    run.to_estimate()
    m = run.answer(2.3, SPHERE_ARM)
    assert m.phase is Phase.RETRACT and m.next_phase is Phase.ARM_COMPENSATION
    assert m.compensated == SPHERE_ARM.as_pose_error()
    assert m.arm_moves == 1 and m.compensations == ("arm",) and m.decisions == ("arm",)
    assert m.hand_command.mode == "retract" and m.hand_command.lines == PLANNED
    assert m.lines == PLANNED  # the arm moves, the lines stay
    assert run.step(2.4, p=run.at_starts()).phase is Phase.RETRACT  # the starts are not open
    m = run.step(2.5, p=run.at_open())
    assert m.phase is Phase.ARM_COMPENSATION
    assert run.actions.palm_errors == [SPHERE_ARM.as_pose_error()]
    (q, X_WP, speed), = run.actions.moves
    np.testing.assert_array_equal(q, Q_START)
    np.testing.assert_allclose(X_WP.translation(), [0.5 + SPHERE_ARM.dx, 0.0, 0.3])
    assert speed == pytest.approx(OPTIONS.palm_speed_mm_s / 1000.0)
    # over the object: up by the approach height first
    assert run.actions.clearances == [pytest.approx(OPTIONS.approach_height_mm / 1000.0)]
    assert m.arm_goal.goal_id == 2 and m.arm_goal.min_duration == 2.0
    assert m.X_WP is X_WP


def test_arm_compensation_enters_pregrasp_once_the_new_goal_settles():
    run = Run()
    run.to_estimate()
    run.answer(2.3, SPHERE_ARM)
    run.step(2.5, p=run.at_open())
    assert run.step(3.0, arm_goal_id=1, arm_done=True).phase is Phase.ARM_COMPENSATION
    assert run.step(3.5, arm_goal_id=2, arm_done=True,
                    arm_v=np.full(7, 0.1)).phase is Phase.ARM_COMPENSATION
    m = run.step(4.0, arm_goal_id=2, arm_done=True)
    assert m.phase is Phase.PREGRASP
    assert m.hand_command.mode == "reach" and m.hand_command.lines == PLANNED
    m = run.settle(4.5)
    assert m.phase is Phase.ESTIMATE
    assert m.request == EstimateRequest(2, "all", PoseError(SPHERE_ARM.dx, 0.0, 0.0))


def test_second_estimate_is_judged_on_what_is_left_after_the_arm_move():
    run = Run()
    run.to_estimate()
    run.answer(2.3, SPHERE_ARM)
    run.step(2.5, p=run.at_open())
    run.step(4.0, **run.arm_settled())
    run.settle(4.5)
    second = estimate(SPHERE_ARM.dx + 0.002, 0.0)
    assert action_of(SPHERE, second.as_pose_error(), True) == "arm"  # as a total: arm again
    residual = second.as_pose_error().relative_to(SPHERE_ARM.as_pose_error())
    assert action_of(SPHERE, residual, True) == "none"
    m = run.answer(5.0, second)
    assert m.phase is Phase.GRASP and m.decisions == ("arm", "none")
    assert m.estimates == (SPHERE_ARM, second)


def test_second_arm_move_compensates_the_new_total_estimate():
    run = Run()
    run.to_estimate()
    run.answer(2.3, SPHERE_ARM)
    run.step(2.5, p=run.at_open())
    run.step(4.0, **run.arm_settled())
    run.settle(4.5)
    second = estimate(2 * SPHERE_ARM.dx, 0.0)
    residual = second.as_pose_error().relative_to(SPHERE_ARM.as_pose_error())
    assert action_of(SPHERE, residual, True) == "arm"
    m = run.answer(5.0, second)
    assert m.phase is Phase.RETRACT and m.next_phase is Phase.ARM_COMPENSATION
    assert m.compensated == second.as_pose_error() and m.arm_moves == 2
    m = run.step(5.2, p=run.at_open())
    assert m.phase is Phase.ARM_COMPENSATION and m.arm_goal.goal_id == 3
    assert run.actions.palm_errors[-1] == second.as_pose_error()
    m = run.step(7.0, **run.arm_settled())
    m = run.settle(7.5)
    assert m.request == EstimateRequest(3, "all", PoseError(second.dx, 0.0, 0.0))


def test_arm_compensations_used_up_the_fingers_compensate():
    run = Run(options=replace(OPTIONS, max_arm_compensations=1))
    run.to_estimate()
    run.answer(2.3, SPHERE_ARM)
    run.step(2.5, p=run.at_open())
    run.step(4.0, **run.arm_settled())
    run.settle(4.5)
    second = estimate(2 * SPHERE_ARM.dx, 0.0)
    residual = second.as_pose_error().relative_to(SPHERE_ARM.as_pose_error())
    assert action_of(SPHERE, residual, True) == "arm"
    m = run.answer(5.0, second)
    assert m.phase is Phase.RETRACT and m.next_phase is Phase.FINGER_COMPENSATION
    assert m.arm_moves == 1 and m.decisions == ("arm", "fingers")
    assert m.compensations == ("arm", "finger")
    assert m.lines == REPLANNED and m.hand_command.lines == PLANNED
    assert m.hand_command.mode == "retract"
    assert "arm compensations used up: the fingers compensate" in m.notes
    assert run.actions.residuals == [residual]  # exact: the same relative_to on the same errors


def test_zero_arm_compensations_allowed_turns_the_first_arm_decision_into_fingers():
    run = Run(options=replace(OPTIONS, max_arm_compensations=0))
    run.to_estimate()
    m = run.answer(2.3, SPHERE_ARM)
    assert m.phase is Phase.RETRACT and m.next_phase is Phase.FINGER_COMPENSATION
    assert m.arm_moves == 0 and m.compensated == PoseError()


def test_block_fingers_and_none_decisions():
    run = Run(rotating=False)
    run.to_estimate()
    assert run.answer(2.3, BLOCK_FINGERS).next_phase is Phase.FINGER_COMPENSATION
    run = Run(rotating=False)
    run.to_estimate()
    assert run.answer(2.3, BLOCK_NONE).phase is Phase.GRASP


def test_invalid_estimate_grasps_as_is_with_a_note():
    run = Run()
    run.to_estimate()
    m = run.answer(2.3, estimate(valid=False, reason="too few contacts"))
    assert m.phase is Phase.GRASP and m.decisions == ("none",)
    assert m.estimates == ()
    assert any("estimate refused: too few contacts" in n for n in m.notes)
    assert m.hand_command.mode == "grasp" and m.hand_command.grasp


def test_served_request_without_estimate_grasps_as_is():
    run = Run()
    run.to_estimate()
    m = run.answer(2.3, NO_ESTIMATE)
    assert m.phase is Phase.GRASP and any("no estimate" in n for n in m.notes)


def test_estimate_timeout_grasps_as_is():
    run = Run()
    run.to_estimate()
    start = run.memory.phase_start
    assert run.step(start + OPTIONS.estimate_timeout_s - 0.01).phase is Phase.ESTIMATE
    m = run.step(start + OPTIONS.estimate_timeout_s + 0.01)
    assert m.phase is Phase.GRASP and "estimate timed out" in m.notes
    assert m.hand_command.mode == "grasp" and m.hand_command.grasp
    assert m.outcome is None


# ----------------------------------------------------------------------------- retract/arm timeouts

@pytest.mark.parametrize("decision, after", [
    (SPHERE_ARM, Phase.ARM_COMPENSATION), (SPHERE_FINGERS, Phase.FINGER_COMPENSATION)])
def test_retract_ends_when_every_commanded_tip_is_within_arrived_of_its_open_tip(decision, after):
    run = Run()
    run.to_estimate()
    run.answer(2.3, decision)
    assert run.step(2.4, p=run.at_open(offset=(0.0, 0.0, 2 * ARRIVED))).phase is Phase.RETRACT
    one_short = run.at_open().reshape(-1, 3)
    one_short[hand.FINGERS.index("middle")] = run.at_starts().reshape(-1, 3)[
        hand.FINGERS.index("middle")]
    assert run.step(2.5, p=one_short.ravel()).phase is Phase.RETRACT  # middle not back yet
    m = run.step(2.6, p=run.at_open(offset=(0.0, 0.0, 0.5 * ARRIVED)))
    assert m.phase is after and m.phase_start == 2.6


def test_retract_timeout_fails_with_retract_timeout():
    run = Run()
    run.to_estimate()
    run.answer(2.3, SPHERE_FINGERS)
    assert run.step(2.3 + OPTIONS.retract_timeout_s - 0.01).phase is Phase.RETRACT
    m = run.step(2.3 + OPTIONS.retract_timeout_s + 0.01)
    assert m.phase is Phase.FAILED and m.outcome == "retract_timeout"


def test_arm_compensation_timeout_fails_with_arm_compensation_timeout():
    run = Run()
    run.to_estimate()
    run.answer(2.3, SPHERE_ARM)
    run.step(2.5, p=run.at_open())
    limit = 2.5 + OPTIONS.arm_compensation_timeout_s
    assert run.step(limit - 0.01).phase is Phase.ARM_COMPENSATION
    m = run.step(limit + 0.01)
    assert m.phase is Phase.FAILED and m.outcome == "arm_compensation_timeout"


def test_unreachable_arm_compensation_fails_with_unreachable():
    run = Run(actions=FakeActions(ik_fails=True))
    run.to_estimate()
    run.answer(2.3, SPHERE_ARM)
    m = run.step(2.5, p=run.at_open())
    assert m.phase is Phase.FAILED and m.outcome == "unreachable"
    assert m.notes[-1] == "no arm configuration reaches the palm pose"


# ----------------------------------------------------------------------------- grasp

def test_grasp_waits_grasp_settle_s_then_lifts_the_palm():
    run = Run("force_coordination")
    run.to_grasp(2.0)
    start = run.memory.phase_start
    assert run.step(start + 0.5 * OPTIONS.grasp_settle_s, s=ALL_GRASP).phase is Phase.GRASP
    m = run.step(start + OPTIONS.grasp_settle_s + 0.01, s=ALL_GRASP)
    assert m.phase is Phase.LIFT
    (q, X_WP, speed), = run.actions.moves
    np.testing.assert_allclose(X_WP.translation(),
                               X_PREGRASP.translation() + [0, 0, OPTIONS.lift_mm / 1000.0])
    np.testing.assert_allclose(X_WP.rotation().matrix(), X_PREGRASP.rotation().matrix())
    assert speed == pytest.approx(OPTIONS.palm_speed_mm_s / 1000.0)
    assert m.arm_goal.goal_id == 2 and m.X_WP is X_WP


def test_grasp_waits_for_every_planned_finger_until_the_timeout():
    run = Run("force_coordination")
    run.to_grasp(2.0)
    start = run.memory.phase_start
    two = states(thumb=GRASP, index=GRASP, middle=CONTACT)
    assert run.step(start + OPTIONS.grasp_settle_s + 0.5, s=two).phase is Phase.GRASP
    assert run.step(start + OPTIONS.grasp_timeout_s - 0.01, s=two).phase is Phase.GRASP
    assert run.step(start + OPTIONS.grasp_timeout_s + 0.01, s=two).phase is Phase.LIFT


def test_grasp_does_not_wait_for_a_finger_that_missed():
    run = Run("force_coordination")
    run.to_grasp(2.0)
    start = run.memory.phase_start
    missed = states(thumb=GRASP, index=GRASP, middle=MISSED)
    assert run.step(start + 0.5 * OPTIONS.grasp_settle_s, s=missed).phase is Phase.GRASP
    assert run.step(start + OPTIONS.grasp_settle_s + 0.01, s=missed).phase is Phase.LIFT


def test_grasp_with_one_finger_grasping_and_the_rest_missed_fails_without_waiting():
    run = Run("force_coordination")
    run.to_grasp(2.0)
    start = run.memory.phase_start
    m = run.step(start + OPTIONS.grasp_settle_s + 0.01,
                 s=states(thumb=GRASP, index=MISSED, middle=MISSED))
    assert m.phase is Phase.FAILED and m.outcome == "no_grasp"


def test_grasp_with_fewer_than_two_grasping_at_timeout_fails_with_no_grasp():
    run = Run("force_coordination")
    run.to_grasp(2.0)
    start = run.memory.phase_start
    one = states(thumb=GRASP, index=CONTACT, middle=MISSED)
    assert run.step(start + OPTIONS.grasp_timeout_s - 0.01, s=one).phase is Phase.GRASP
    m = run.step(start + OPTIONS.grasp_timeout_s + 0.01, s=one)
    assert m.phase is Phase.FAILED and m.outcome == "no_grasp"
    assert m.notes[-1] == "1 finger(s) grasping"


def test_grasp_ignores_unplanned_fingers_grasping():
    run = Run("force_coordination")
    run.to_grasp(2.0)
    start = run.memory.phase_start
    m = run.step(start + OPTIONS.grasp_timeout_s + 0.01,
                 s=states(thumb=GRASP, ring=GRASP, little=GRASP))
    assert m.phase is Phase.FAILED and m.outcome == "no_grasp"


def test_unreachable_lift_fails_with_unreachable():
    run = Run("force_coordination", actions=FakeActions(ik_fails=True))
    run.to_grasp(2.0)
    m = run.step(run.memory.phase_start + OPTIONS.grasp_settle_s + 0.01, s=ALL_GRASP)
    assert m.phase is Phase.FAILED and m.outcome == "unreachable"
    assert "no arm configuration" in m.notes[-1]


# ----------------------------------------------------------------------------- lift, hold, shake

def test_lift_enters_hold_when_the_lift_motion_settles():
    run = Run("force_coordination")
    run.to_lift()
    start = run.memory.phase_start
    assert run.step(start + 0.5, contact=HOLDING, arm_goal_id=1,
                    arm_done=True).phase is Phase.LIFT  # the approach goal: old
    assert run.step(start + 0.6, contact=HOLDING, arm_goal_id=2,
                    arm_done=False).phase is Phase.LIFT
    m = run.step(start + 0.7, contact=HOLDING, arm_goal_id=2, arm_done=True)
    assert m.phase is Phase.HOLD and m.phase_start == start + 0.7


def test_lift_timeout_fails_with_lift_timeout():
    run = Run("force_coordination")
    run.to_lift()
    start = run.memory.phase_start
    assert run.step(start + OPTIONS.lift_timeout_s - 0.01, contact=HOLDING).phase is Phase.LIFT
    m = run.step(start + OPTIONS.lift_timeout_s + 0.01, contact=HOLDING)
    assert m.phase is Phase.FAILED and m.outcome == "lift_timeout"


def test_hold_enters_shake_after_hold_s():
    run = Run("force_coordination")
    run.to_hold()
    start = run.memory.phase_start
    X_lifted = run.memory.X_WP
    assert run.step(start + OPTIONS.hold_s - 0.01, contact=HOLDING).phase is Phase.HOLD
    m = run.step(start + OPTIONS.hold_s + 0.01, contact=HOLDING)
    assert m.phase is Phase.SHAKE
    (q, X_WP, amplitude, speed), = run.actions.shakes
    assert X_WP is X_lifted
    assert amplitude == pytest.approx(OPTIONS.shake_mm / 1000.0)
    assert speed == pytest.approx(OPTIONS.shake_speed_mm_s / 1000.0)
    assert m.arm_goal.goal_id == 3 and m.arm_goal.max_speed == SHAKE_SPEED
    assert m.arm_goal.min_duration == 1.5


def test_hold_succeeds_directly_without_shake():
    run = Run("force_coordination", options=replace(OPTIONS, shake_mm=0.0))
    run.to_hold()
    m = run.step(run.memory.phase_start + OPTIONS.hold_s + 0.01, contact=HOLDING)
    assert m.phase is Phase.SUCCESS and m.outcome == "" and m.done
    assert run.actions.shakes == []


def test_shake_succeeds_when_the_shake_motion_settles():
    run = Run("force_coordination")
    run.to_shake()
    start = run.memory.phase_start
    assert run.step(start + 0.5, contact=HOLDING, arm_goal_id=2,
                    arm_done=True).phase is Phase.SHAKE  # the lift goal: old
    m = run.step(start + 1.0, contact=HOLDING, arm_goal_id=3, arm_done=True)
    assert m.phase is Phase.SUCCESS and m.outcome == ""


def test_shake_lasts_at_least_0_2_s_even_if_the_arm_reports_done_at_once():
    run = Run("force_coordination")
    run.to_shake()
    start = run.memory.phase_start
    assert run.step(start + 0.1, contact=HOLDING, **run.arm_settled()).phase is Phase.SHAKE
    assert run.step(start + 0.25, contact=HOLDING, **run.arm_settled()).phase is Phase.SUCCESS


def test_shake_timeout_fails_with_shake_timeout():
    run = Run("force_coordination")
    run.to_shake()
    start = run.memory.phase_start
    assert run.step(start + OPTIONS.shake_timeout_s - 0.01, contact=HOLDING).phase is Phase.SHAKE
    m = run.step(start + OPTIONS.shake_timeout_s + 0.01, contact=HOLDING)
    assert m.phase is Phase.FAILED and m.outcome == "shake_timeout"


@pytest.mark.parametrize("phase", ["lift", "hold", "shake"])
def test_contact_lost_for_drop_time_fails_with_dropped(phase):
    run = Run("force_coordination")
    getattr(run, f"to_{phase}")()
    t0 = run.memory.phase_start + 0.05
    one = contacts("thumb")
    assert run.step(t0, contact=one).phase is Phase(phase)
    assert run.step(t0 + 0.5 * DROP_TIME, contact=one).phase is Phase(phase)
    m = run.step(t0 + DROP_TIME + 0.001, contact=one)
    assert m.phase is Phase.FAILED and m.outcome == "dropped"
    assert m.notes[-1] == f"1 fingertip(s) touching in {phase}"


@pytest.mark.parametrize("phase", ["lift", "hold", "shake"])
def test_brief_contact_loss_does_not_fail(phase):
    run = Run("force_coordination")
    getattr(run, f"to_{phase}")()
    t0 = run.memory.phase_start + 0.05
    run.step(t0, contact=contacts())
    run.step(t0 + 0.6 * DROP_TIME, contact=HOLDING)  # regained: the drop timer resets
    run.step(t0 + 0.7 * DROP_TIME, contact=contacts("index"))
    m = run.step(t0 + 1.3 * DROP_TIME, contact=contacts("index"))
    assert m.phase is Phase(phase) and m.lost_since == pytest.approx(t0 + 0.7 * DROP_TIME)


def test_ring_and_little_contacts_count_for_holding():
    run = Run("force_coordination")
    run.to_hold()
    t0 = run.memory.phase_start + 0.05
    run.step(t0, contact=contacts("ring", "little"))
    m = run.step(t0 + 2 * DROP_TIME, contact=contacts("ring", "little"))
    assert m.phase is Phase.HOLD and m.lost_since is None



def test_contact_loss_spanning_lift_to_hold_counts_from_its_start():
    run = Run("force_coordination")
    run.to_lift()
    t0 = run.memory.phase_start + 0.5
    one = contacts("thumb")
    run.step(t0, contact=one)
    assert run.step(t0 + 0.5 * DROP_TIME, contact=one, **run.arm_settled()).phase is Phase.HOLD
    m = run.step(t0 + DROP_TIME + 0.001, contact=one)
    assert m.phase is Phase.FAILED and m.outcome == "dropped"


def test_contact_loss_spanning_hold_to_shake_counts_from_its_start():
    run = Run("force_coordination")
    run.to_hold()
    t0 = run.memory.phase_start + OPTIONS.hold_s - 0.5 * DROP_TIME
    one = contacts("thumb")
    run.step(t0, contact=one)
    m = run.step(t0 + 0.6 * DROP_TIME, contact=one)
    assert m.phase is Phase.SHAKE and m.lost_since == pytest.approx(t0)
    m = run.step(t0 + DROP_TIME + 0.001, contact=one)
    assert m.phase is Phase.FAILED and m.outcome == "dropped"
    assert m.notes[-1] == "1 fingertip(s) touching in shake"


def test_drop_timer_starts_afresh_in_lift():
    run = Run("force_coordination")
    run.to_grasp()
    run.step(run.memory.phase_start + 0.1, s=ALL_GRASP, contact=contacts())  # no drop in grasp
    m = run.step(run.memory.phase_start + OPTIONS.grasp_settle_s + 0.05, s=ALL_GRASP,
                 contact=contacts("thumb"))
    assert m.phase is Phase.LIFT and m.lost_since is None
    t = m.phase_start
    assert run.step(t + 0.01, contact=contacts("thumb")).lost_since == pytest.approx(t + 0.01)
    assert run.step(t + 0.5 * DROP_TIME, contact=contacts("thumb")).phase is Phase.LIFT


def test_hold_without_shake_does_not_succeed_while_fewer_than_two_fingertips_touch():
    run = Run("force_coordination", options=replace(OPTIONS, shake_mm=0.0))
    run.to_hold()
    t = run.memory.phase_start + OPTIONS.hold_s + 0.01
    assert run.step(t, contact=contacts("index")).phase is Phase.HOLD
    m = run.step(t + 0.5 * DROP_TIME, contact=contacts("index", "ring"))
    assert m.phase is Phase.SUCCESS and m.outcome == ""


def test_hold_without_shake_fails_dropped_if_the_contact_stays_lost():
    run = Run("force_coordination", options=replace(OPTIONS, shake_mm=0.0))
    run.to_hold()
    t = run.memory.phase_start + OPTIONS.hold_s + 0.01
    assert run.step(t, contact=contacts()).phase is Phase.HOLD
    m = run.step(t + DROP_TIME + 0.001, contact=contacts())
    assert m.phase is Phase.FAILED and m.outcome == "dropped"
    assert run.actions.shakes == []


# ----------------------------------------------------------------------------- terminal, log

@pytest.mark.parametrize("terminal", ["success", "failed"])
def test_a_terminal_memory_never_changes(terminal):
    run = Run("force_coordination", options=replace(OPTIONS, shake_mm=0.0))
    if terminal == "success":
        run.to_hold()
        run.step(run.memory.phase_start + OPTIONS.hold_s + 0.01, contact=HOLDING)
    else:
        run.step(OPTIONS.approach_timeout_s + 1.0)
    done = run.memory
    assert done.phase is Phase(terminal) and done.done
    for t, inputs in [(100.0, {}), (101.0, dict(arm_goal_id=99, arm_done=True, s=ALL_GRASP,
                                               contact=contacts(), served=9, est=SPHERE_ARM))]:
        assert run.step(t, **inputs) is done


def test_phase_log_records_name_start_end_in_order():
    run = Run("adaptive")
    run.to_estimate(2.0)  # estimate from 2.15
    run.answer(2.3, SPHERE_FINGERS)
    run.step(2.5, p=run.at_starts(REPLANNED))  # not open yet
    run.step(2.7, p=run.at_open())
    run.settle(3.0)  # grasp from 3.15
    run.step(3.15 + OPTIONS.grasp_settle_s + 0.05, s=ALL_GRASP, contact=HOLDING)  # lift 3.7
    run.step(4.7, contact=HOLDING, **run.arm_settled())  # hold
    run.step(4.7 + OPTIONS.hold_s + 0.05, contact=HOLDING)  # shake 5.75
    m = run.step(7.0, contact=HOLDING, **run.arm_settled())
    assert m.phase is Phase.SUCCESS
    assert [phase.value for phase, _, _ in m.log] == [
        "approach", "pregrasp", "estimate", "retract", "finger_compensation",
        "grasp", "lift", "hold", "shake"]
    starts = [start for _, start, _ in m.log]
    np.testing.assert_allclose(starts, [0.0, 1.0, 2.15, 2.3, 2.7, 3.15, 3.7, 4.7, 5.75])
    for (_, _, end), (_, next_start, _) in zip(m.log, m.log[1:]):
        assert end == next_start
    assert m.log[-1][2] == m.phase_start == 7.0


def test_failure_is_logged_after_the_failed_phase():
    run = Run()
    run.to_estimate(2.0)
    m = run.step(2.15 + OPTIONS.estimate_timeout_s + 0.05)  # grasp as is, from 2.7
    m = run.step(2.7 + OPTIONS.grasp_timeout_s + 0.05)  # nobody grasps
    assert m.phase is Phase.FAILED and m.outcome == "no_grasp"
    np.testing.assert_allclose(np.array([e[1:] for e in m.log]),
                               [[0.0, 1.0], [1.0, 2.15], [2.15, 2.7], [2.7, 5.75]])
    assert [e[0].value for e in m.log] == ["approach", "pregrasp", "estimate", "grasp"]


# ----------------------------------------------------------------------------- the probe finger

def _probe_run(**kwargs) -> Run:
    return Run("adaptive", actions=FakeActions(rotating=False, probe=PROBE, **kwargs))


WITH_PROBE = states(thumb=CONTACT, index=CONTACT, middle=CONTACT, ring=CONTACT)


def test_probing_pregrasp_waits_for_the_probe_finger_too():
    run = _probe_run()
    run.to_pregrasp()
    assert run.settle(2.0, s=ALL_CONTACT).phase is Phase.PREGRASP  # ring (the probe) still FREE
    m = run.settle(3.0, s=WITH_PROBE)
    assert m.phase is Phase.ESTIMATE and m.request.components == "angle"


def test_probe_touching_alone_counts_as_contact():
    run = _probe_run()
    run.to_pregrasp()
    m = run.settle(2.0, s=states(thumb=MISSED, index=MISSED, middle=MISSED, ring=CONTACT))
    assert m.phase is Phase.ESTIMATE


def test_probe_retracts_when_the_others_grasp_and_does_not_count_for_the_grasp():
    run = _probe_run()
    run.to_pregrasp()
    run.settle(2.0, s=WITH_PROBE)
    m = run.answer(2.3, BLOCK_NONE)
    assert m.phase is Phase.GRASP and m.probing
    assert m.hand_command.mode == "grasp" and m.hand_command.grasp
    assert m.hand_command.probe == "retract"
    # the three grasp fingers grasping suffice: the retracting probe is not waited for
    m = run.step(2.3 + OPTIONS.grasp_settle_s + 0.05, s=ALL_GRASP)
    assert m.phase is Phase.LIFT


def test_probing_retract_waits_for_the_probe_to_open_before_the_arm_moves():
    run = _probe_run()
    run.to_pregrasp()
    run.settle(2.0, s=WITH_PROBE)
    m = run.answer(2.3, BLOCK_ARM)
    assert m.phase is Phase.RETRACT and m.hand_command.probe == "retract"
    assert run.step(2.5, p=run.at_open(probe=False)).phase is Phase.RETRACT  # probe not back
    m = run.step(2.6, p=run.at_open(probe=True))
    assert m.phase is Phase.ARM_COMPENSATION
    m = run.step(4.0, **run.arm_settled())
    assert m.phase is Phase.PREGRASP and m.probing and m.hand_command.probe == "reach"
    m = run.settle(4.5, s=WITH_PROBE)
    assert m.phase is Phase.ESTIMATE
    assert m.request == EstimateRequest(2, "position", PoseError(0.0, 0.0, BLOCK_ARM.dtheta))


def test_finger_compensation_drops_the_probe_after_retracting_it_with_the_others():
    run = _probe_run()
    run.to_pregrasp()
    run.settle(2.0, s=WITH_PROBE)
    m = run.answer(2.3, BLOCK_FINGERS)
    assert m.phase is Phase.RETRACT and m.lines == REPLANNED and not m.probing
    assert m.hand_command.mode == "retract" and m.hand_command.lines == PLANNED
    assert m.hand_command.probe == "retract"  # the probe goes back to the open hand too
    m = run.step(2.7, p=run.at_open(PLANNED, probe=True))
    assert m.phase is Phase.FINGER_COMPENSATION and m.hand_command.probe == ""
    assert m.hand_command.lines == REPLANNED
    m = run.settle(3.0, s=ALL_CONTACT)  # the probe (ring) no longer waited for
    assert m.phase is Phase.GRASP and m.hand_command.probe == ""


def test_finger_compensation_retract_waits_for_the_probe_to_open_too():
    run = _probe_run()
    run.to_pregrasp()
    run.settle(2.0, s=WITH_PROBE)
    run.answer(2.3, BLOCK_FINGERS)
    probe_away = run.at_open(PLANNED, probe=True).reshape(-1, 3)
    probe_away[hand.FINGERS.index("ring")] = PROBE[1].end  # the probe still at its contact
    assert run.step(2.5, p=probe_away.ravel()).phase is Phase.RETRACT
    assert run.step(2.7, p=run.at_open(PLANNED, probe=True)).phase is Phase.FINGER_COMPENSATION


def test_shake_does_not_succeed_while_fewer_than_two_fingertips_touch():
    run = Run("force_coordination")
    run.to_shake()
    t = run.memory.phase_start + 0.3
    m = run.step(t, contact=contacts("thumb"), **run.arm_settled())
    assert m.phase is Phase.SHAKE
    m = run.step(t + 0.01, contact=HOLDING, **run.arm_settled())
    assert m.phase is Phase.SUCCESS


# ----------------------------------------------------------------------------- finger faults
# A dead tactile sensor and a stuck finger look the same to the supervisor: a planned finger
# that never reports contact, so its reference runs to the end of its line (MISSED) or it is
# still approaching when the pre-grasp times out (FREE). The adaptive strategy deals with it at
# the grasp; the baselines grasp with every planned finger.

TWO_TOUCHED = states(thumb=CONTACT, index=CONTACT, middle=MISSED)


def _silent_middle(**actions) -> Run:
    """An adaptive run whose pre-grasp ended with the middle finger missed, now estimating."""
    run = Run("adaptive", actions=FakeActions(**actions))
    run.to_pregrasp()
    m = run.settle(2.0, s=TWO_TOUCHED)
    assert m.phase is Phase.ESTIMATE and m.silent == ("middle",)
    return run


def test_a_finger_that_ends_the_pregrasp_missed_is_left_out_if_the_others_hold():
    run = _silent_middle()
    m = run.answer(2.3, SPHERE_NONE)
    assert m.phase is Phase.GRASP and m.outcome is None
    assert m.silent == m.released == ("middle",)
    assert set(run.actions.remainders) == {(PLANNED, ("middle",))}
    assert m.grasp_forces == (2.0, 2.0, 0.0)
    command = m.hand_command
    assert command.mode == "grasp" and command.grasp and command.released == ("middle",)
    assert command.grasp_forces == (2.0, 2.0, 0.0)
    assert "grasping without middle, which never reported contact" in m.notes[-1]
    assert "dQ = -0.100" in m.notes[-1]
    # the grasp does not wait for the released finger
    m = run.step(m.phase_start + OPTIONS.grasp_settle_s + 0.05,
                 s=states(thumb=GRASP, index=GRASP), contact=contacts("thumb", "index"))
    assert m.phase is Phase.LIFT


def test_a_finger_still_approaching_at_the_pregrasp_timeout_is_left_out_too():
    run = Run("adaptive")
    run.to_pregrasp(1.0)
    m = run.step(1.0 + OPTIONS.pregrasp_timeout_s + 0.01,
                 s=states(thumb=CONTACT, middle=CONTACT, index=FREE))
    assert m.phase is Phase.ESTIMATE and m.silent == ("index",)
    m = run.answer(m.phase_start + 0.05, SPHERE_NONE)
    assert m.phase is Phase.GRASP and m.released == ("index",)
    assert "pregrasp timed out" in m.notes
    assert m.notes[-1].startswith("grasping without index")


def _missed_throughout(s=TWO_TOUCHED, **actions):
    """An adaptive run (no arm compensation allowed) whose planned fingers miss as ``s`` says
    in the pre-grasp and again on the replanned lines; the estimate says "grasp as is"."""
    run = Run("adaptive", actions=FakeActions(**actions),
              options=replace(OPTIONS, max_arm_compensations=0))
    run.to_pregrasp()
    run.settle(2.0, s=s)
    m = run.answer(2.3, SPHERE_NONE)
    # The misses overrule "grasp as is" when the other fingers alone do not hold the object.
    assert m.phase is Phase.RETRACT and m.next_phase is Phase.FINGER_COMPENSATION
    assert m.decisions == ("fingers",)
    assert "found no contact and the other fingers alone do not hold" in m.notes[-1]
    run.step(2.5, p=run.at_open())
    assert run.memory.phase is Phase.FINGER_COMPENSATION
    return run.settle(3.0, s=s)


def test_fingers_without_contact_fail_the_grasp_with_missed_if_the_rest_lack_closure():
    m = _missed_throughout(remaining_dq=0.02)
    assert m.phase is Phase.FAILED and m.outcome == "missed"
    assert m.notes[-1] == ("middle never reported contact; the other fingers' expected contacts "
                           "give no force closure (dQ = 0.020)")
    assert m.log[-1][0] is Phase.FINGER_COMPENSATION


def test_a_single_finger_left_fails_naming_the_others():
    m = _missed_throughout(s=states(thumb=CONTACT, index=MISSED, middle=MISSED))
    assert m.phase is Phase.FAILED and m.outcome == "missed"
    assert m.notes[-1].startswith("index, middle never reported contact")
    assert "dQ = inf" in m.notes[-1]


def test_fingers_without_contact_fail_with_missed_if_no_forces_hold_the_object():
    m = _missed_throughout(remaining_holds=False)
    assert m.phase is Phase.FAILED and m.outcome == "missed"
    assert "no grasp forces within the fingertip limit" in m.notes[-1]


def _lag(**by_finger) -> np.ndarray:
    """Tracking errors (m), 0 unless given by finger name."""
    lag = np.zeros(len(hand.FINGERS))
    for f, v in by_finger.items():
        lag[hand.FINGERS.index(f)] = v
    return lag


def test_a_finger_held_back_without_a_touch_is_a_finger_fault():
    run = Run("adaptive", actions=FakeActions(remaining_dq=0.02))
    run.to_pregrasp()
    run.step(1.5, s=states(thumb=CONTACT), tracking_error=_lag(middle=0.9 * BLOCKED_LAG))
    assert run.memory.blocked == ()
    run.step(1.6, s=states(thumb=CONTACT), tracking_error=_lag(middle=1.1 * BLOCKED_LAG))
    assert run.memory.blocked == ("middle",)
    assert run.memory.notes[-1].startswith("held back without a touch at t = 1.60 s")
    # a touching finger's lag is its contact force, not a fault
    run.step(1.7, s=TWO_TOUCHED, tracking_error=_lag(thumb=0.01, middle=0.01))
    assert run.memory.blocked == ("middle",)
    m = run.settle(2.0, s=TWO_TOUCHED)
    assert m.phase is Phase.ESTIMATE and m.silent == ("middle",)
    m = run.answer(2.3, SPHERE_NONE)
    assert m.phase is Phase.FAILED and m.outcome == "finger_fault"
    assert m.notes[-1].startswith("middle never reported contact (middle held back")


def test_a_refused_or_timed_out_estimate_also_leaves_the_silent_finger_out():
    run = _silent_middle()
    m = run.answer(2.3, estimate(valid=False, reason="too few contacts"))
    assert m.phase is Phase.GRASP and m.released == ("middle",)
    run = _silent_middle()
    m = run.step(run.memory.phase_start + OPTIONS.estimate_timeout_s + 0.05)
    assert m.phase is Phase.GRASP and m.released == ("middle",)
    assert "estimate timed out" in m.notes


def _silent_after_finger_compensation(**options) -> Run:
    """An adaptive run whose finger compensation has just ended with the middle finger missed."""
    run = Run("adaptive", options=replace(OPTIONS, **options))
    run.to_pregrasp()
    run.settle(2.0, s=TWO_TOUCHED)
    run.answer(2.3, SPHERE_FINGERS)
    run.step(2.5, p=run.at_open())
    assert run.memory.phase is Phase.FINGER_COMPENSATION
    run.settle(3.0, s=TWO_TOUCHED)
    return run


def test_a_finger_silent_after_the_finger_compensation_makes_the_arm_compensate():
    run = _silent_after_finger_compensation()
    m = run.memory
    assert m.phase is Phase.ESTIMATE and m.escalating and m.silent == ("middle",)
    assert m.request.request_id == 2 and m.request.components == "all"
    assert "middle found no contact after the finger compensation" in m.notes[-1]
    # the estimate's own decision would be fingers again; the arm moves instead, and the
    # hand goes back to the planned lines
    m = run.answer(3.5, SPHERE_FINGERS)
    assert m.phase is Phase.RETRACT and m.next_phase is Phase.ARM_COMPENSATION
    assert m.decisions == ("fingers", "arm") and m.compensations == ("finger", "arm")
    assert m.lines == run.actions.planned_lines and not m.escalating
    assert m.compensated == SPHERE_FINGERS.as_pose_error() and m.arm_moves == 1
    assert m.notes[-1] == "the fingers could not compensate: the arm moves by the estimate"


def test_a_refused_estimate_in_an_escalation_moves_the_arm_by_the_last_estimate():
    run = _silent_after_finger_compensation()
    m = run.answer(3.5, estimate(valid=False, reason="needs at least 3 contacts, got 2"))
    assert m.phase is Phase.RETRACT and m.next_phase is Phase.ARM_COMPENSATION
    assert m.estimates == (SPHERE_FINGERS,)  # not counted twice
    assert m.compensated == SPHERE_FINGERS.as_pose_error() and m.arm_moves == 1
    assert "estimate refused: needs at least 3 contacts, got 2; the last estimate stands" in m.notes


def test_with_the_arm_compensations_used_up_the_grasp_goes_on_without_the_silent_finger():
    run = _silent_after_finger_compensation(max_arm_compensations=0)
    m = run.memory
    assert m.phase is Phase.GRASP and m.released == ("middle",)
    assert run.actions.remainders == [(REPLANNED, ("middle",))]


def test_under_impedance_a_finger_pressing_the_object_is_not_taken_as_held_back():
    run = Run("impedance")
    run.to_pregrasp(1.0)
    m = run.step(1.5, tracking_error=_lag(middle=0.01))
    assert m.blocked == () and m.phase is Phase.PREGRASP


def test_a_held_back_finger_does_not_make_the_arm_compensate():
    run = Run("adaptive")
    run.to_pregrasp()
    run.settle(2.0, s=TWO_TOUCHED)
    run.answer(2.3, SPHERE_FINGERS)
    run.step(2.5, p=run.at_open())
    run.step(2.8, s=states(thumb=CONTACT), tracking_error=_lag(middle=0.01))
    m = run.settle(3.0, s=TWO_TOUCHED)
    assert m.blocked == ("middle",) and m.phase is Phase.GRASP and m.released == ("middle",)


def test_a_later_pregrasp_with_every_finger_touching_keeps_them_all():
    run = _silent_middle()
    run.answer(2.3, SPHERE_ARM)
    run.step(2.5, p=run.at_open())
    run.step(4.0, **run.arm_settled())
    assert run.memory.phase is Phase.PREGRASP
    run.settle(4.5)
    # the object where the arm went: the residual is SPHERE_ARM minus itself, exactly 0, so
    # "none" (a shift of 0.0 <= eps1 = 0.0)
    m = run.answer(5.0, SPHERE_ARM)
    assert m.phase is Phase.GRASP and m.silent == m.released == () and m.grasp_forces == ()
    assert m.hand_command.released == () and run.actions.remainders == []


def test_force_coordination_grasps_with_every_planned_finger_even_a_missed_one():
    run = Run("force_coordination")
    run.to_pregrasp()
    m = run.settle(2.0, s=TWO_TOUCHED)
    assert m.phase is Phase.GRASP and m.silent == m.released == ()
    assert m.hand_command.released == () and run.actions.remainders == []


def test_impedance_never_leaves_a_finger_out():
    run = Run("impedance")
    run.to_pregrasp(1.0)
    run.step(2.0, s=TWO_TOUCHED, p=run.at_ends())
    m = run.step(2.0 + OPTIONS.settle_s + 0.05, s=TWO_TOUCHED, p=run.at_ends())
    assert m.phase is Phase.GRASP and m.released == () and run.actions.remainders == []


# --- the search when the contacts cannot determine the pose

def _refused_with_search(dx, dy=0.0, dtheta=0.0):
    return replace(estimate(valid=False, reason="needs at least 2 contacts, got 1"),
                   search=PoseError(dx, dy, dtheta))


def test_the_request_carries_the_swept_paths_of_the_fingers_that_missed():
    run = Run("adaptive")
    run.to_pregrasp()
    m = run.settle(2.0, s=states(thumb=CONTACT, index=CONTACT, middle=MISSED))
    assert m.phase is Phase.ESTIMATE
    assert [p.finger for p in m.request.swept] == ["middle"]
    run = Run("adaptive")
    run.to_pregrasp()
    assert run.settle(2.0).request.swept == ()


def test_a_refused_estimate_with_a_search_pose_moves_the_arm_at_most_one_step_towards_it():
    run = Run()
    run.to_estimate()
    m = run.answer(2.3, _refused_with_search(0.030, 0.0))
    assert m.phase is Phase.RETRACT and m.next_phase is Phase.ARM_COMPENSATION
    step = OPTIONS.max_search_step_mm / 1000.0
    assert m.compensated.dx == pytest.approx(step) and m.compensated.dy == 0.0
    assert m.searches == (m.compensated,) and m.arm_moves == 0 and m.estimates == ()
    assert m.decisions == ("search",) and m.compensations == ("search",)
    assert m.lines == run.actions.planned_lines
    assert "search 1: the arm moves the hand by (15.0, 0.0) mm" in m.notes[-1]
    run.step(2.5, p=run.at_open())
    assert run.memory.phase is Phase.ARM_COMPENSATION
    assert run.actions.palm_errors[-1] == m.compensated
    run.step(4.0, **run.arm_settled())
    m = run.settle(4.5)
    assert m.phase is Phase.ESTIMATE
    assert m.request == EstimateRequest(2, "all", PoseError(step, 0.0, 0.0))
    # Now the contacts determine the pose: the rule decides on what is left of it.
    m = run.answer(5.0, estimate(step + 0.001, 0.0))
    assert m.phase is Phase.GRASP and m.decisions == ("search", "none")


def test_the_search_stops_after_max_search_moves_and_when_the_hand_is_already_there():
    run = Run(options=replace(OPTIONS, max_search_moves=1))
    run.to_estimate()
    run.answer(2.3, _refused_with_search(0.005, 0.004))
    run.step(2.5, p=run.at_open())
    run.step(4.0, **run.arm_settled())
    run.settle(4.5)
    m = run.answer(5.0, _refused_with_search(0.012, 0.0))
    assert m.phase is Phase.GRASP and m.decisions == ("search", "none")
    assert "grasping as is" in m.notes[-1]
    run = Run()
    run.to_estimate()
    m = run.answer(2.3, _refused_with_search(0.0006, 0.0, np.radians(0.5)))
    assert m.phase is Phase.GRASP and m.decisions == ("none",) and m.searches == ()


def test_a_pregrasp_without_a_touch_searches_where_the_misses_leave_room():
    """Every planned finger missed: the adaptive strategy asks the estimator where the misses
    leave room, and moves the arm there; a second untouched pre-grasp with no search left, or
    an answer without a search pose, ends with no_contact."""
    missed = states(thumb=MISSED, index=MISSED, middle=MISSED)
    run = Run("adaptive", options=replace(OPTIONS, max_search_moves=1))
    run.to_pregrasp()
    m = run.settle(2.0, s=missed)
    assert m.phase is Phase.ESTIMATE and m.untouched
    assert [p.finger for p in m.request.swept] == ["thumb", "index", "middle"]
    assert "no finger touching: looking where the misses leave room" in m.notes[-1]
    m = run.answer(2.3, replace(_refused_with_search(0.010), reason="needs at least 3 "
                                "contacts, got 0"))
    assert m.phase is Phase.RETRACT and m.decisions == ("search",) and not m.untouched
    run.step(2.5, p=run.at_open())
    run.step(4.0, **run.arm_settled())
    m = run.settle(4.5, s=missed)
    assert m.phase is Phase.FAILED and m.outcome == "no_contact"
    run = Run("adaptive")
    run.to_pregrasp()
    run.settle(2.0, s=missed)
    m = run.answer(2.3, estimate(valid=False, reason="needs at least 3 contacts, got 0"))
    assert m.phase is Phase.FAILED and m.outcome == "no_contact"
    assert "the misses give no search move" in m.notes[-1]


def test_a_non_rotating_body_searches_in_the_angle_stage_again():
    run = Run(rotating=False)
    run.to_estimate()
    m = run.answer(2.3, _refused_with_search(0.004, 0.0, np.radians(8.0)))
    assert m.compensated.dtheta == pytest.approx(np.radians(8.0)) and m.arm_moves == 0
    run.step(2.5, p=run.at_open())
    run.step(4.0, **run.arm_settled())
    assert run.settle(4.5).request.components == "angle"


def test_only_lines_aimed_by_an_estimate_use_the_refined_overtravel():
    run = Run()
    assert not run.to_pregrasp().hand_command.refined
    run.settle(2.0)
    m = run.answer(2.3, SPHERE_FINGERS)
    m = run.step(2.5, p=run.at_open())
    assert m.phase is Phase.FINGER_COMPENSATION and m.hand_command.refined
    run = Run()
    run.to_estimate()
    run.answer(2.3, SPHERE_ARM)
    run.step(2.5, p=run.at_open())
    m = run.step(4.0, **run.arm_settled())
    assert m.phase is Phase.PREGRASP and m.hand_command.refined
    run = Run()
    run.to_estimate()
    run.answer(2.3, _refused_with_search(0.010))
    run.step(2.5, p=run.at_open())
    m = run.step(4.0, **run.arm_settled())
    assert m.phase is Phase.PREGRASP and not m.hand_command.refined
