"""Planned grasps: force closure at zero error, consistent geometry, deterministic, shipped."""

from dataclasses import replace

import numpy as np
import pytest

from adagrasp_drake import cli, objects

from adagrasp_drake.robot import hand
from adagrasp_drake.robot.finger_kinematics import FINGER
from adagrasp_drake.paths import diagrams_dir
from adagrasp_drake.grasp import planning
from adagrasp_drake.grasp.planning import (
    PLANS_FILE,
    load_plans,
    plan_difference,
    plan_from_data,
    plan_grasp,
    plan_to_data,
    planned_grasp,
    shipped_plans,
)

NAMES = [o.name for o in objects.catalog()]


def _shape_family(obj) -> str:
    """The object's shape, a cone (a frustum with no top) counted apart from the frustums."""
    return "cone" if getattr(obj, "top_radius", None) == 0.0 else obj.shape


def _first_of_each_shape_family() -> list[str]:
    """The first catalog object of each shape family: planning one takes 4-25 s, so the suite
    plans these again and ``adagrasp plans --check`` (run by CI after the tests) all of them."""
    firsts = {}
    for obj in objects.catalog():
        firsts.setdefault(_shape_family(obj), obj.name)
    return list(firsts.values())


FAMILY_FIRSTS = _first_of_each_shape_family()


@pytest.mark.parametrize("name", NAMES)
def test_every_shipped_plan_is_a_force_closure_grasp_with_consistent_geometry(name):
    obj = objects.get(name)
    plan = shipped_plans()[name]
    assert plan.dq < 0.0
    assert plan.finger_names[0] == "thumb" and len(plan.fingers) >= 3
    for finger in plan.fingers:
        # E on the surface, d its inward unit normal, I back along the normal and clear.
        assert abs(obj.signed_distance(finger.E)) < 1e-12
        _, n = obj.closest_surface_point(finger.E)
        assert finger.d == pytest.approx(-n, abs=1e-9)
        back = finger.I - finger.E
        assert np.linalg.norm(back) >= 0.004 - 1e-12
        assert back / np.linalg.norm(back) == pytest.approx(-finger.d, abs=1e-12)
        # The kinematics put the tip centre where the plan says, one tip radius off the surface.
        X_OB = plan.X_OP.multiply(hand.FINGER_BASES[finger.finger])
        assert X_OB.multiply(FINGER.forward(finger.q_contact)) == pytest.approx(
            finger.tip_at_contact, abs=1e-12)
        assert FINGER.within_limits(finger.q_contact)
        assert obj.signed_distance(finger.tip_at_contact) >= hand.FINGERTIP_RADIUS - 1e-5
        start = X_OB.inverse().multiply(finger.tip_at_contact + (finger.I - finger.E))
        assert FINGER.is_reachable(start)
        assert 0.0 < finger.force <= 10.0


def test_the_first_object_in_the_catalog_of_each_of_the_six_shape_families_is_replanned():
    families = [_shape_family(objects.get(name)) for name in FAMILY_FIRSTS]
    assert sorted(families) == ["cone", "cuboid", "cylinder", "frustum", "prism", "sphere"]
    assert FAMILY_FIRSTS[:2] == ["sphere_d40", "cylinder_d30_h100"]


@pytest.mark.slow
@pytest.mark.parametrize("name", FAMILY_FIRSTS)
def test_the_shipped_plan_is_the_planners_for_the_first_object_of_each_shape_family(name):
    # the planner's best plan whose palm pose the arm reaches at the default placement
    from adagrasp_drake.sim.diagram import default_reachability

    plan = plan_grasp(objects.get(name), palm_reachable=default_reachability(name))
    assert plan_difference(shipped_plans()[name], plan) is None


def test_sphere_contacts_push_through_its_centre():
    obj = objects.get("sphere_d72")
    plan = planned_grasp("sphere_d72")
    for finger in plan.fingers:
        towards_centre = obj.p_OCm - finger.E
        assert finger.d == pytest.approx(towards_centre / np.linalg.norm(towards_centre), abs=1e-9)


def test_cuboid_grasp_opposes_the_thumb_to_the_fingers_on_side_faces():
    obj = objects.get("cuboid_40x60x200")
    plan = planned_grasp("cuboid_40x60x200")
    half = np.array([obj.size_x, obj.size_y]) / 2
    for finger in plan.fingers:
        # On a side face: the horizontal normal is an axis, the point on that face's plane.
        axis = int(np.argmax(np.abs(finger.d[:2])))
        assert abs(finger.d[2]) < 1e-12 and abs(abs(finger.d[axis]) - 1.0) < 1e-12
        assert abs(abs(finger.E[axis]) - half[axis]) < 1e-12
        assert 0.0 < finger.E[2] < obj.height
    thumb = plan.fingers[0].d
    others = np.mean([f.d for f in plan.fingers[1:]], axis=0)
    assert thumb @ others < 0.0


def test_planning_is_deterministic():
    first = plan_grasp(objects.get("sphere_d60"))
    second = plan_grasp(objects.get("sphere_d60"))
    # exact: the same function on the same input in one process
    assert first.X_OP.IsExactlyEqualTo(second.X_OP) and first.dq == second.dq
    for a, b in zip(first.fingers, second.fingers):
        assert np.array_equal(a.E, b.E) and a.force == b.force


def test_unused_finger_is_named_in_the_error():
    plan = planned_grasp("sphere_d80")
    unused = next(f for f in hand.FINGERS if f not in plan.finger_names)
    with pytest.raises(ValueError, match=unused):
        plan.finger(unused)


def test_a_finger_in_a_symmetry_plane_of_the_sphere_touches_in_that_plane():
    """Palm over the sphere with its axis in the middle finger's flexion plane (y_P = 10 mm):
    the layout is mirror-symmetric about that plane, so the contact is in it too."""
    from adagrasp_drake.grasp.planning import _finger_plan, _Palm

    obj = objects.get("sphere_d72")
    y_middle = hand.FINGER_BASES["middle"].translation()[1]
    palm = _Palm("top", 0.0, obj.height + 0.18, 0.06, gy=y_middle)
    plan = _finger_plan(obj, "middle", palm.X_OP())
    assert plan is not None
    E_P = palm.X_OP().inverse().multiply(plan.E)
    assert E_P[1] == pytest.approx(y_middle, abs=1e-9)
    assert plan.q_contact[0] == pytest.approx(0.0, abs=1e-12)  # no abduction needed


@pytest.mark.slow
def test_a_plan_for_a_scene_keeps_the_palm_within_the_arms_reach():
    """The long cylinder's best grasp is out of the arm's reach at the default table; the
    shipped plan is the best grasp the arm can make there, the one its trials use."""
    from pydrake.systems.framework import DiagramBuilder

    from adagrasp_drake.robot.arm_ik import palm_reachability
    from adagrasp_drake.sim.scene import SceneConfig, add_scene

    scene = add_scene(DiagramBuilder(), SceneConfig(object="cylinder_d40_h200"))
    reachable = palm_reachability(scene.plant, scene.plant.CreateDefaultContext(),
                                  scene.X_WO_nominal)
    free = plan_grasp(objects.get("cylinder_d40_h200"))
    assert not reachable(free.X_OP)
    plan = planned_grasp("cylinder_d40_h200")
    # exact: both plans come from the same candidate list, sorted by dq
    assert reachable(plan.X_OP) and plan.dq < 0.0 and plan.dq >= free.dq


def test_every_catalog_object_ships_its_plan_and_it_reads_back_exactly():
    assert sorted(shipped_plans()) == sorted(NAMES)
    for name in ("sphere_d72", "cuboid_40x60x200"):
        plan = shipped_plans()[name]
        again = plan_from_data(plan_to_data(plan))
        # exact: YAML writes a float's shortest repr, which reads back to the same double
        assert plan_to_data(again) == plan_to_data(plan)
        assert again.X_OP.IsExactlyEqualTo(plan.X_OP)


def test_a_shipped_plan_is_what_the_planner_computes_now():
    shipped = shipped_plans()["sphere_d72"]
    assert plan_difference(shipped, plan_grasp(objects.get("sphere_d72"))) is None


def test_plans_differ_only_beyond_the_tolerance_and_the_difference_names_the_field():
    plan = shipped_plans()["sphere_d72"]
    index = next(i for i, f in enumerate(plan.fingers) if f.finger == "index")

    def moved(dx):
        fingers = list(plan.fingers)
        fingers[index] = replace(fingers[index], E=fingers[index].E + [dx, 0.0, 0.0])
        return replace(plan, fingers=tuple(fingers))

    assert plan_difference(plan, moved(1e-12)) is None
    assert plan_difference(plan, moved(2e-5)) == "index E differs by 2e-05 (tolerance 1e-09)"
    assert plan_difference(plan, replace(plan, dq=float("nan"))).startswith("dq differs")
    assert plan_difference(plan, replace(plan, approach="side")) == "approach 'top' != 'side'"
    other = shipped_plans()["sphere_d80"]
    assert plan_difference(plan, other) == "object 'sphere_d72' != 'sphere_d80'"


def test_plans_check_passes_the_planners_plan_and_names_an_object_whose_plan_moved(
        monkeypatch, capsys):
    assert cli.main(["plans", "--check", "--objects", "sphere_d40"]) == 0
    assert "1 planned again: each shipped plan is the planner's" in capsys.readouterr().out
    real = planning.plan_grasp
    monkeypatch.setattr(planning, "plan_grasp",
                        lambda obj, **kw: replace(real(obj, **kw), dq=-1.0))
    assert cli.main(["plans", "--check", "--objects", "sphere_d40"]) == 1
    error = capsys.readouterr().err
    assert "1 of 1 shipped plans differ from the planner's: sphere_d40: dq differs by" in error
    assert "adagrasp plans --out diagrams/planned_grasps.yaml" in error


def test_an_object_outside_the_catalog_is_planned_on_the_fly():
    assert "sphere_d55" not in shipped_plans()
    assert planned_grasp("sphere_d55").dq < 0.0


@pytest.mark.parametrize("text, message", [
    ("plans: [{object: sphere_d72}]\n", "planned grasp of 'sphere_d72': malformed"),
    ("plans: 3\n", "plans file"),
    ("[unclosed\n", "plans file"),
])
def test_a_malformed_plans_file_is_refused_naming_it_and_the_command(tmp_path, text, message):
    path = tmp_path / PLANS_FILE
    path.write_text(text)
    with pytest.raises(ValueError, match=message) as error:
        load_plans(path)
    assert str(path) in str(error.value) and "adagrasp plans --out" in str(error.value)


def test_plans_command_replans_the_named_objects_and_keeps_the_others(tmp_path, capsys):
    out = tmp_path / PLANS_FILE
    out.write_text((diagrams_dir() / PLANS_FILE).read_text())
    assert cli.main(["plans", "--out", str(out), "--objects", "sphere_d40"]) == 0
    assert "30 planned grasps" in capsys.readouterr().out
    written = load_plans(out)
    assert sorted(written) == sorted(NAMES)
    assert plan_difference(written["sphere_d40"], shipped_plans()["sphere_d40"]) is None
    assert cli.main(["plans", "--out", str(tmp_path), "--objects", "sphere_d40"]) == 2
