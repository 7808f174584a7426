"""finger_control: the hybrid impedance/force laws and the state function, without Drake systems."""

import math

import numpy as np
import pytest

from adagrasp_drake import objects

from adagrasp_drake.robot import hand
from adagrasp_drake.control.finger_control import (CONTACT, FREE, GRASP, MAX_FINGERTIP_FORCE,
                                                   MISSED, ControlGains, FingerCommand, FingerState,
                                                   default_contact_force, position_compliance,
                                                   step)
from adagrasp_drake.robot.finger_kinematics import FINGER

H = 0.002
"""Controller period of these tests, s."""
Q0 = np.array([0.0, 0.0, 1.0])
D = np.array([1.0, 0.0, 0.0])
GAINS = ControlGains()


def _command(mode="reach", gap=0.003, **kw):
    I = FINGER.forward(Q0) + hand.FINGERTIP_RADIUS * D
    return FingerCommand(mode, E=I + gap * D, d=D, I=I, **kw)


def _run(state, cmd, force, n, q=Q0, **kw):
    for _ in range(n):
        state = step(state, cmd, q, force, GAINS, H, **kw)
    return state


def _progress(state, cmd):
    """How far the commanded tip centre is along d from the line's start, m."""
    return float((state.x_c - cmd.tip_line[0]) @ cmd.d)


def _touched(cmd, **kw):
    """A finger that reached 1 mm and then felt the contact force for the debounce window."""
    state = _run(FingerState(), cmd, 0.0, 100, **kw)
    return _run(state, cmd, cmd.contact_force, GAINS.debounce, **kw)


def test_reach_moves_the_commanded_tip_along_d_at_the_commanded_speed():
    cmd = _command(speed=0.004)
    state = _run(FingerState(), cmd, 0.0, 250)  # 0.5 s
    assert state.s == FREE
    offset = state.x_c - cmd.tip_line[0]
    assert np.linalg.norm(offset - (offset @ D) * D) < 1e-9  # on the line
    # 2 mm of reference travel; the critically damped impedance adds no lag in free space.
    assert _progress(state, cmd) == pytest.approx(0.002, abs=1e-6)
    assert np.allclose(FINGER.forward(state.q_c), state.x_c, atol=1e-9)
    assert np.allclose(FINGER.jacobian(state.q_c) @ state.v_c, 0.004 * D, atol=1e-6)


def test_reach_from_off_the_line_goes_to_the_line_start_first():
    cmd = _command(speed=0.004)
    q_off = Q0 + np.array([0.0, 0.05, 0.0])
    state = _run(FingerState(), cmd, 0.0, 2, q=q_off)
    assert np.allclose(state.p1, cmd.tip_line[0])
    assert np.allclose(state.p0, FINGER.forward(q_off))


def test_touch_switches_to_contact_after_exactly_the_debounce_samples():
    cmd = _command()
    state = _run(FingerState(), cmd, 0.0, 50)
    # exact: the force fed in is the same touch_threshold() of the same input, so the code's
    # F_n >= F_on holds at equality
    F_on = GAINS.touch_threshold(cmd.contact_force)
    state = _run(state, cmd, F_on, GAINS.debounce - 1)
    assert state.s == FREE
    state = _run(state, cmd, F_on, 1)
    assert state.s == CONTACT
    assert state.sigma == pytest.approx(50 * cmd.speed * H)  # the reference stopped on touch


def test_a_touch_shorter_than_the_debounce_window_is_ignored():
    cmd = _command()
    state = _run(FingerState(), cmd, 0.0, 50)
    state = _run(state, cmd, 1.0, GAINS.debounce - 1)
    state = _run(state, cmd, 0.0, 1)
    state = _run(state, cmd, 1.0, GAINS.debounce - 1)
    assert state.s == FREE


def test_force_control_advances_below_the_setpoint_and_backs_off_above_it():
    cmd = _command(contact_force=0.5)
    state = _touched(cmd)
    start = _progress(state, cmd)
    below = _run(state, cmd, 0.3, 20)
    above = _run(state, cmd, 0.7, 20)
    assert _progress(below, cmd) > start + 1e-6 and below.s == CONTACT
    assert _progress(above, cmd) < start - 1e-6 and above.s == CONTACT
    # The step per period is C_d k_i e_f h along d.
    C_d = float(D @ position_compliance(Q0) @ D) + GAINS.contact_compliance(0.5)
    one = _run(state, cmd, 0.3, 1)
    assert _progress(one, cmd) - start == pytest.approx(C_d * GAINS.force_ki * 0.2 * H, rel=1e-6)


def test_lost_contact_returns_to_reach_after_the_lost_samples():
    cmd = _command()
    state = _touched(cmd)
    state = _run(state, cmd, 0.0, GAINS.lost_samples - 1)
    assert state.s == CONTACT
    state = _run(state, cmd, 0.0, 1)
    assert state.s == FREE
    before = _progress(state, cmd)
    state = _run(state, cmd, 0.0, 10)
    assert _progress(state, cmd) > before  # reaching on again along the line


def test_nothing_on_the_line_gives_missed_at_the_end_of_the_overtravel():
    cmd = _command(gap=0.003, overtravel=0.005, speed=0.02)
    state = FingerState()
    steps = 0
    while state.s != MISSED and steps < 10_000:
        state = step(state, cmd, Q0, 0.0, GAINS, H)
        steps += 1
    # 8 mm at 20 mm/s is 200 periods; the commanded point stops at E + overtravel.
    assert steps == pytest.approx(200, abs=2)
    assert np.allclose(state.x_c, cmd.tip_line[1] + 0.005 * D, atol=1e-4)
    held = _run(state, cmd, 0.0, 50)
    assert held.s == MISSED and np.allclose(held.x_c, state.x_c)


def test_an_unreachable_line_gives_missed_and_holds_the_last_reachable_point():
    I = FINGER.forward(Q0) + hand.FINGERTIP_RADIUS * np.array([-1.0, 0.0, 0.0])
    cmd = FingerCommand("reach", E=I - 0.01 * D, d=-D, I=I)
    state = _run(FingerState(), cmd, 0.0, 20)
    assert state.s == MISSED
    assert FINGER.is_reachable(state.x_c)
    assert np.all(np.isfinite(state.q_c))


def test_grasp_puts_the_target_inside_the_object_by_the_fingers_own_stiffness():
    cmd = _command(contact_force=0.2)
    state = _touched(cmd)
    before = state.x_c.copy()
    grasp = FingerCommand("grasp", E=cmd.E, d=cmd.d, I=cmd.I, contact_force=0.2, grasp_force=2.0)
    entered = _run(state, grasp, 0.2, 1)
    assert entered.s == GRASP
    assert np.linalg.norm(entered.x_c - before) < 1e-5  # no step on entry
    # The measured fingertip (Q0, pressing with 0.2 N) is the anchor; the target is the position
    # loop's deflection at F_g plus the skin's extra penetration further along d. The measured
    # force is not fed back.
    offset = (float(D @ position_compliance(Q0) @ D) * 2.0 + GAINS.skin_penetration(2.0)
              - GAINS.skin_penetration(0.2))
    target = FINGER.forward(Q0) + offset * D
    for force in (0.0, 2.0, 9.0):
        settled = _run(entered, grasp, force, 1000)
        assert settled.s == GRASP
        assert np.allclose(settled.x_c, target, atol=1e-7)


def test_grasp_without_a_touch_reaches_first_and_grasps_on_touch():
    grasp = _command(mode="grasp", contact_force=0.2, grasp_force=1.0)
    state = _run(FingerState(), grasp, 0.0, 50)
    assert state.s == FREE and _progress(state, grasp) > 0
    state = _run(state, grasp, 0.2, GAINS.debounce)
    assert state.s == GRASP


def test_retract_goes_back_to_the_line_start():
    cmd = _command(gap=0.003)
    state = _run(FingerState(), cmd, 0.0, 400)
    back = FingerCommand("retract", E=cmd.E, d=cmd.d, I=cmd.I, speed=0.01)
    state = _run(state, back, 0.0, 400)
    assert state.s == FREE
    assert np.allclose(state.x_c, back.tip_line[0], atol=1e-9)


def test_idle_holds_the_commanded_point():
    cmd = _command()
    state = _run(FingerState(), cmd, 0.0, 100)
    held = _run(state, FingerCommand("idle"), 0.0, 100)
    assert np.allclose(held.x_c, state.x_c) and np.allclose(held.v_c, 0.0)


def test_impedance_only_never_switches_and_stops_at_the_planned_point():
    cmd = _command(gap=0.003, speed=0.02)
    state = _run(FingerState(), cmd, 5.0, 50, impedance_only=True)
    assert state.s == FREE
    state = _run(state, cmd, 0.0, 1000, impedance_only=True)
    assert state.s == FREE  # no "missed" either: it stops at E, without overtravel
    assert np.allclose(state.x_c, cmd.tip_line[1], atol=1e-6)
    # Pushed back with F it yields F/K (the impedance), and stays in s = 0.
    pushed = _run(state, cmd, 1.0, 2000, impedance_only=True)
    assert pushed.s == FREE
    assert _progress(pushed, cmd) == pytest.approx(0.003 - 1.0 / GAINS.stiffness, abs=1e-6)
    grasp = FingerCommand("grasp", E=cmd.E, d=cmd.d, I=cmd.I, grasp_force=1.0)
    assert _run(pushed, grasp, 1.0, 1, impedance_only=True).s == GRASP


def test_state_packs_and_unpacks_unchanged():
    state = _run(FingerState(), _command(), 0.3, 7)
    again = FingerState.unpack(state.pack())
    assert np.array_equal(again.pack(), state.pack())  # exact: values copied, no arithmetic
    assert state.pack().shape == (FingerState.SIZE,)


def test_position_compliance_is_symmetric_positive_and_4x_smaller_for_the_thumb():
    C = position_compliance(Q0)
    assert np.allclose(C, C.T) and np.all(np.linalg.eigvalsh(C) > -1e-15)
    assert np.allclose(position_compliance(Q0, hand.THUMB_STRENGTH), C / hand.THUMB_STRENGTH)


@pytest.mark.parametrize("name, height, expected", [
    # block: m = 0.13454 kg, mu 0.3: sliding 0.396 N, tipping m g 0.0155 / 0.05 = 0.409 N.
    ("block_31x62x100", 0.05, 0.13454 * 9.81 * 0.3 / 3),
    # cuboid 40x60x200: m = 0.336 kg, mu 0.5: sliding 1.648 N, tipping m g 0.02 / 0.1 = 0.659 N.
    ("cuboid_40x60x200", 0.1, 0.336 * 9.81 * 0.02 / 0.1 / 3),
    # a sphere stands on a point: no tipping margin, so the floor of 0.05 N.
    ("sphere_d72", 0.036, 0.05),
])
def test_default_contact_force_is_a_third_of_the_smaller_of_sliding_and_tipping(
        name, height, expected):
    assert default_contact_force(objects.get(name), height, [1.0, 0.0, 0.0]) == pytest.approx(
        expected, rel=1e-6)


def test_default_contact_force_uses_the_footprint_along_the_push():
    block = objects.get("block_31x62x100")
    along_x = default_contact_force(block, 0.09, [1.0, 0.0, 0.0])  # 15.5 mm to the edge
    along_y = default_contact_force(block, 0.09, [0.0, 1.0, 0.0])  # 31 mm to the edge
    assert along_x == pytest.approx(0.13454 * 9.81 * 0.0155 / 0.09 / 3, rel=1e-6)
    assert along_y == pytest.approx(0.13454 * 9.81 * 0.3 / 3, rel=1e-6)  # sliding binds


@pytest.mark.parametrize("height, push, field", [
    (0.0, [1, 0, 0], "contact_height"), (0.2, [1, 0, 0], "contact_height"),
    (math.nan, [1, 0, 0], "contact_height"), (0.05, [0, 0, 1], "push_direction"),
])
def test_default_contact_force_rejects_bad_input(height, push, field):
    with pytest.raises(ValueError, match=field):
        default_contact_force(objects.get("block_31x62x100"), height, push)


@pytest.mark.parametrize("kwargs, field", [
    ({"d": [0.0, 0.0, 0.0]}, "d"),
    ({"d": [1.0, 1.0, 0.0]}, "d"),
    ({"E": [math.nan, 0.0, 0.0]}, "E"),
    ({"I": [0.0, 0.0]}, "I"),
    ({"contact_force": -0.1}, "contact_force"),
    ({"grasp_force": -1.0}, "grasp_force"),
    ({"grasp_force": MAX_FINGERTIP_FORCE + 0.1}, "grasp_force"),
    ({"grasp_force": math.inf}, "grasp_force"),
    ({"mode": "push"}, "mode"),
    ({"speed": 0.0}, "speed"),
    ({"overtravel": -0.01}, "overtravel"),
])
def test_bad_finger_commands_are_rejected_naming_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        FingerCommand(**kwargs)


def test_bad_gains_are_rejected_naming_the_field():
    with pytest.raises(ValueError, match="stiffness"):
        ControlGains(stiffness=0.0)
    with pytest.raises(ValueError, match="off_force"):
        ControlGains(on_force=0.02, off_force=0.05)


def test_touch_threshold_is_at_most_a_fraction_of_the_contact_force():
    assert GAINS.touch_threshold(5.0) == GAINS.on_force  # exact: min() returns on_force itself
    assert GAINS.touch_threshold(0.1) == pytest.approx(GAINS.touch_fraction * 0.1)
    assert GAINS.release_threshold(0.05) < GAINS.touch_threshold(0.05)


def test_a_missed_finger_that_is_then_pressed_is_in_contact():
    """The object came to a finger that had run out of line: debounced touch, contact state."""
    cmd = _command(gap=0.003, overtravel=0.005, speed=0.02)
    state = FingerState()
    for _ in range(300):
        state = step(state, cmd, Q0, 0.0, GAINS, H)
    assert state.s == MISSED
    touched = _run(state, cmd, 0.3, GAINS.debounce)
    assert touched.s == CONTACT


def test_out_of_reach_while_pressing_is_not_missed():
    """An object shoved against a finger at its limit: the line leaves the workspace, but the
    finger feels the object, so it turns to contact rather than -1."""
    I = FINGER.forward(Q0) + hand.FINGERTIP_RADIUS * np.array([-1.0, 0.0, 0.0])
    cmd = FingerCommand("reach", E=I - 0.01 * D, d=-D, I=I)
    state = _run(FingerState(), cmd, 0.5, GAINS.debounce + 2)
    assert state.s == CONTACT
