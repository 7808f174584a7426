"""Every catalog object's grasp diagram builds at its nominal pose: the plan it uses is one the arm
reaches at the palm pose, above it where the approach starts, and 20 mm off along ±x and ±y
(issue 18, item 6)."""

import pytest

from adagrasp_drake import objects
from adagrasp_drake.robot.arm_ik import palm_reachability
from adagrasp_drake.sim.diagram import REACH_MARGIN, build_grasp_diagram
from adagrasp_drake.sim.scenario import Scenario

pytestmark = pytest.mark.slow  # four cylinders plan again with the arm's inverse kinematics

NAMES = [obj.name for obj in objects.catalog()]


@pytest.mark.parametrize("name", NAMES)
def test_the_diagram_builds_with_a_plan_the_arm_reaches_with_margin(name):
    scenario = Scenario(object=name)
    grasp = build_grasp_diagram(scenario)
    plan, scene = grasp.plan, grasp.scene
    assert plan.dq < 0.0 and len(plan.fingers) >= 2
    reachable = palm_reachability(
        scene.plant, scene.plant.CreateDefaultContext(), scene.X_WO_nominal,
        approach_height=scenario.sequence.approach_height_mm / 1000.0, margin=REACH_MARGIN)
    assert reachable(plan.X_OP)
