"""FingerApproach: the one home of the fingers' forces, speeds and overtravel."""

import pytest

from adagrasp_drake.robot.approach import FingerApproach
from adagrasp_drake.control.finger_control import FingerCommand
from adagrasp_drake.sim.scenario import ControllerOptions


def test_the_scenario_options_and_the_finger_command_take_their_defaults_from_here():
    # exact: the options hold the same numbers in mm, and mm -> m of these figures is exact
    assert ControllerOptions().approach() == FingerApproach()
    command = FingerCommand()
    assert (command.contact_force, command.speed, command.overtravel) == (
        FingerApproach.contact_force, FingerApproach.approach_speed, FingerApproach.overtravel)


def test_options_in_mm_become_si_units():
    options = ControllerOptions(contact_force_n=0.2, approach_speed_mm_s=8.0,
                                lead_speed_mm_s=40.0, overtravel_mm=12.0,
                                grasp_force_scale=2.0, min_grasp_force_n=0.0)
    approach = options.approach()
    assert approach.approach_speed == pytest.approx(0.008)
    assert approach.lead_speed == pytest.approx(0.040)
    assert approach.overtravel == pytest.approx(0.012)
    assert (approach.contact_force, approach.grasp_force_scale, approach.min_grasp_force) == \
        (0.2, 2.0, 0.0)


@pytest.mark.parametrize("field, value, message", [
    ("contact_force", 0.0, "> 0"),
    ("approach_speed", -0.004, "> 0"),
    ("lead_speed", float("nan"), "finite"),
    ("overtravel", float("inf"), "finite"),
    ("grasp_force_scale", "1.5", "finite"),
    ("min_grasp_force", -1.0, ">= 0"),
])
def test_a_bad_figure_is_refused_naming_the_field(field, value, message):
    with pytest.raises(ValueError, match=rf"finger approach {field} must be .*{message}"):
        FingerApproach(**{field: value})
