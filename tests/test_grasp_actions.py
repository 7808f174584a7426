"""What is left of a planned grasp when fingers drop out (the supervisor's finger-fault check)."""

import math

import numpy as np
import pytest

from adagrasp_drake import objects
from adagrasp_drake.control.finger_control import MAX_FINGERTIP_FORCE
from adagrasp_drake.grasp.forces import grasp_forces
from adagrasp_drake.control.grasp_actions import remaining_grasp
from adagrasp_drake.grasp.forces import commanded_grasp_force
from adagrasp_drake.grasp.kinematic_grasp import GraspSimulator
from adagrasp_drake.grasp.planning import grasp_quality, planned_grasp
from adagrasp_drake.objects.pose import PoseError

SCALE, MINIMUM = 1.5, 1.0


def _remaining(name: str, dropped, lines=None):
    obj, plan = objects.get(name), planned_grasp(name)
    lines = GraspSimulator(obj, plan).lines if lines is None else lines
    return obj, plan, lines, remaining_grasp(obj, plan.finger_names, lines, dropped,
                                             grasp_force_scale=SCALE, min_grasp_force=MINIMUM)


def test_nothing_dropped_gives_the_plans_quality_and_forces():
    obj, plan, _, rest = _remaining("sphere_d72", ())
    assert rest.dq == pytest.approx(plan.dq, abs=1e-9)
    planned = [commanded_grasp_force(f.force, SCALE, MINIMUM) for f in plan.fingers]
    assert rest.grasp_forces == pytest.approx(planned, abs=1e-6)


def test_the_sphere_without_its_little_finger_still_has_force_closure_and_new_forces():
    obj, plan, lines, rest = _remaining("sphere_d72", ("little",))
    kept = [i for i, f in enumerate(plan.finger_names) if f != "little"]
    points = np.array([lines[i].E for i in kept])
    normals = np.array([lines[i].d for i in kept])
    assert rest.dq == pytest.approx(grasp_quality(obj, points, normals)) and rest.dq < 0.0
    little = plan.finger_names.index("little")
    assert rest.grasp_forces[little] == 0.0  # exact: assigned to a dropped finger
    expected = grasp_forces(points, normals, obj.friction_fingertip, mass=obj.mass,
                            center=obj.p_OCm).normal_forces
    assert [rest.grasp_forces[i] for i in kept] == pytest.approx(
        [commanded_grasp_force(f, SCALE, MINIMUM) for f in expected])
    assert all(MINIMUM <= rest.grasp_forces[i] <= MAX_FINGERTIP_FORCE for i in kept)


@pytest.mark.parametrize("dropped", [("thumb",), ("middle",), ("ring",)])
def test_the_block_loses_force_closure_with_any_of_its_three_fingers(dropped):
    _, _, _, rest = _remaining("block_31x62x100", dropped)
    # exact at 0: without the middle finger two fingers are left, whose wrench hull is flat
    # (rank 5) with the origin on it; q_distance then returns 0.0 itself (its tolerances are
    # 1e-12 and 1e-9 of the wrench scale), not a rounded 0
    assert rest.dq >= 0.0


def test_fewer_than_two_fingers_left_is_no_grasp_at_all():
    _, _, _, rest = _remaining("block_31x62x100", ("thumb", "middle"))
    assert rest.dq == math.inf and rest.grasp_forces is None


def test_fingers_without_a_line_do_not_count():
    obj, plan, lines, _ = _remaining("sphere_d72", ())
    lines = tuple(None if f in ("index", "middle") else line
                  for f, line in zip(plan.finger_names, lines))
    *_, rest = _remaining("sphere_d72", ("thumb", "ring"), lines)
    assert rest.dq == math.inf and rest.grasp_forces is None


def test_contacts_that_cannot_hold_the_weight_within_the_limit_give_no_forces():
    heavy = objects.Sphere(0.036, density=200 * objects.get("sphere_d72").density)
    plan = planned_grasp("sphere_d72")
    lines = GraspSimulator(objects.get("sphere_d72"), plan).lines
    rest = remaining_grasp(heavy, plan.finger_names, lines, ("little",),
                           grasp_force_scale=SCALE, min_grasp_force=MINIMUM)
    assert rest.dq < 0.0 and rest.grasp_forces is None


def test_no_finger_holds_less_than_the_noisy_sensor_needs_to_keep_reporting_its_touch():
    from adagrasp_drake.sim.diagram import build_grasp_diagram
    from adagrasp_drake.sim.scenario import Scenario

    noisy = Scenario(object="sphere_d72")
    ideal = Scenario(object="sphere_d72")
    ideal.tactile.ideal = True
    forces = {}
    for name, scenario in (("noisy", noisy), ("ideal", ideal)):
        forces[name] = build_grasp_diagram(scenario.validate()).actions.contact_forces
    floor = noisy.tactile.held_force_floor()
    assert floor == pytest.approx(0.09)
    # a sphere has no tipping margin: without noise its fingers hold the 0.05 N minimum
    assert min(forces["ideal"]) == pytest.approx(0.05)
    assert min(forces["noisy"]) == pytest.approx(floor)
    assert all(n >= i for n, i in zip(forces["noisy"], forces["ideal"]))


def test_an_arm_compensation_lifts_the_open_hand_clear_before_it_moves_across():
    from adagrasp_drake.control.grasp_actions import GraspActions
    from adagrasp_drake.sim.diagram import build_grasp_diagram
    from adagrasp_drake.sim.scenario import Scenario

    grasp = build_grasp_diagram(Scenario(object="sphere_d72").validate())
    actions: GraspActions = grasp.actions
    start = actions.start_arm(0.0)
    q0 = start.waypoints[0]
    goal = actions.palm_pose(PoseError(0.02, -0.01, 0.0))
    motion = actions.move_over(q0, goal, speed=0.06, clearance=0.05)
    heights = np.array([actions._palm(q).translation() for q in motion.waypoints])
    here = actions._palm(q0).translation()
    # the palm first rises, then crosses at the raised height, then comes down to the goal
    top = here[2] + 0.05
    assert heights[:, 2].max() == pytest.approx(top, abs=1e-3)
    crossing = heights[np.abs(heights[:, 2] - top) < 1e-3]
    assert crossing[0][:2] == pytest.approx(here[:2], abs=1e-3)
    assert crossing[-1][:2] == pytest.approx(goal.translation()[:2], abs=1e-3)
    np.testing.assert_allclose(heights[-1], goal.translation(), atol=1e-3)
    length = 0.05 + np.linalg.norm(goal.translation()[:2] - here[:2]) + 0.05
    assert motion.duration == pytest.approx(length / 0.06, rel=1e-6)


def test_lines_aimed_by_an_estimate_count_a_miss_after_the_refined_overtravel():
    from adagrasp_drake.sim.diagram import build_grasp_diagram
    from adagrasp_drake.sim.scenario import Scenario

    scenario = Scenario(object="sphere_d72")
    scenario.controller.refined_overtravel_mm = 12.0
    actions = build_grasp_diagram(scenario.validate()).actions
    lines = actions.planned_lines
    first = actions.command("reach", lines)
    aimed = actions.command("reach", lines, refined=True)
    finger = actions.fingers[0]
    assert first[finger].overtravel == pytest.approx(0.030)
    assert aimed[finger].overtravel == pytest.approx(0.012)
    # the swept path of a miss ends the overtravel past the expected contact
    (path,) = actions.swept_paths(lines, False, (finger,), refined=True)
    line = lines[0]
    assert path.end == pytest.approx(np.asarray(line.tip) + 0.012 * np.asarray(line.d))
    assert path.start == pytest.approx(np.asarray(line.tip) - line.s * np.asarray(line.d))


def test_synchronised_lead_speeds_bring_the_fingers_to_their_contacts_together():
    from adagrasp_drake.control.grasp_actions import synchronised_lead_speeds

    leads, lines = [0.050, 0.040, 0.030, 0.001], [0.010, 0.004, 0.030, 0.002]
    v = synchronised_lead_speeds(leads, lines, 0.025, 0.008)
    arrivals = [lead / s + line / 0.008 for lead, s, line in zip(leads, v, lines)]
    # the slowest (50 mm lead + 10 mm line, or 30 + 30) sets the time; the others are slowed
    slowest = max(0.050 / 0.025 + 0.010 / 0.008, 0.030 / 0.025 + 0.030 / 0.008)
    assert max(v) <= 0.025 and min(v) >= 0.008
    assert arrivals[:3] == pytest.approx([slowest] * 3)
    # a lead too short to wait on is taken at the approach speed: that finger arrives early
    assert v[3] == pytest.approx(0.008) and arrivals[3] < slowest


def test_a_reach_command_slows_the_leads_of_the_fingers_nearer_their_contacts():
    from adagrasp_drake.robot.approach import OPEN_TIP
    from adagrasp_drake.sim.diagram import build_grasp_diagram
    from adagrasp_drake.sim.scenario import Scenario

    actions = build_grasp_diagram(Scenario(object="sphere_d72").validate()).actions
    command = actions.command("reach", actions.planned_lines)
    times = []
    for finger in actions.fingers:
        c = command[finger]
        I_c, E_c = c.tip_line
        times.append(np.linalg.norm(I_c - OPEN_TIP) / c.lead_speed
                     + np.linalg.norm(E_c - I_c) / c.speed)
        assert c.speed <= c.lead_speed <= 0.025 + 1e-12
    assert max(times) - min(times) < 1e-9
    retract = actions.command("retract", actions.planned_lines)
    assert all(retract[f].lead_speed == pytest.approx(0.025) for f in actions.fingers)


def test_the_impedance_baseline_keeps_its_plain_approach():
    from adagrasp_drake.sim.diagram import build_grasp_diagram
    from adagrasp_drake.sim.scenario import Scenario

    actions = build_grasp_diagram(Scenario(object="sphere_d72",
                                           strategy="impedance").validate()).actions
    command = actions.command("reach", actions.planned_lines)
    assert all(command[f].lead_speed == pytest.approx(0.025) for f in actions.fingers)
