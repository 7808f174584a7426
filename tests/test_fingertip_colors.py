"""FingertipColors: the state-to-colour map, and the system setting Meshcat's colours on change."""

import colorsys
import itertools
import math
import struct

import numpy as np
import pytest
from pydrake.geometry import Capsule, Rgba

from adagrasp_drake.control.finger_control import CONTACT, FREE, GRASP, MISSED
from adagrasp_drake.objects import OBJECT_RGBA
from adagrasp_drake.systems.fingertip_colors import STATE_COLORS, FingertipColors, state_color
from adagrasp_drake.sim.visualization import start_meshcat


def _hue_deg(rgba) -> float:
    return 360.0 * colorsys.rgb_to_hsv(*rgba[:3])[0]


def _hue_gap(a: float, b: float) -> float:
    return abs((a - b + 180.0) % 360.0 - 180.0)


def test_each_state_has_its_own_colour_far_in_hue_from_the_object_orange():
    assert set(STATE_COLORS) == {FREE, CONTACT, GRASP, MISSED}
    hues = {s: _hue_deg(c) for s, c in STATE_COLORS.items()}
    for a, b in itertools.combinations(hues, 2):
        assert _hue_gap(hues[a], hues[b]) >= 30.0, (a, b, hues)
    orange = _hue_deg(OBJECT_RGBA)
    assert all(_hue_gap(h, orange) >= 60.0 for h in hues.values()), hues
    assert all(c[3] == 1.0 and colorsys.rgb_to_hsv(*c[:3])[1] >= 0.7
               for c in STATE_COLORS.values())


@pytest.mark.parametrize("s, state", [(0.0, FREE), (1.0, CONTACT), (2.0, GRASP),
                                      (-1.0, MISSED), (1.04, CONTACT)])
def test_state_color_maps_state_function_values(s, state):
    # exact here and below: the colours are STATE_COLORS' constants, passed through
    assert state_color(s) == STATE_COLORS[state]


@pytest.mark.parametrize("s", [0.5, 3.0, -2.0, math.nan, math.inf])
def test_state_color_rejects_other_values(s):
    with pytest.raises(ValueError, match="state function value"):
        state_color(s)


def test_system_rejects_no_paths_and_bad_periods():
    meshcat = start_meshcat()
    with pytest.raises(ValueError, match="at least one"):
        FingertipColors(meshcat, [])
    for period in (0.0, -0.04, 2.0, math.nan):
        with pytest.raises(ValueError, match="period"):
            FingertipColors(meshcat, ["/drake/tip"], period=period)


def _packed_color(meshcat, path: str) -> tuple[float, ...]:
    """The RGBA Meshcat holds for ``path``'s ``color`` (its msgpack message ends in 4 doubles)."""
    packed = meshcat._GetPackedProperty(path, "color")
    assert packed, f"no colour set at {path}"
    return struct.unpack(">xdxdxdxd", packed[-36:])


class RecordingMeshcat:
    """A Meshcat whose property calls, live and into the recording, are logged."""

    def __init__(self, meshcat):
        self.meshcat = meshcat
        self.live = []
        self.keyframes = []
        outer = self

        class Animation:
            def frame(self, t):
                return meshcat.get_mutable_recording().frame(t)

            def SetProperty(self, frame, path, name, value):
                outer.keyframes.append((frame, path, name, tuple(value)))
                meshcat.get_mutable_recording().SetProperty(frame, path, name, value)

        self.animation = Animation()

    def SetProperty(self, path, name, value):
        self.live.append((path, name, tuple(value)))
        self.meshcat.SetProperty(path, name, value)

    def get_mutable_recording(self):
        return self.animation


PATHS = [f"/drake/test_tips/tip{i}" for i in range(4)]


@pytest.fixture
def tips():
    """A Meshcat with four capsules and a FingertipColors on them: (meshcat, logger, system,
    context)."""
    meshcat = start_meshcat()
    for path in PATHS:
        meshcat.SetObject(path, Capsule(0.01, 0.025), Rgba(0.5, 0.5, 0.5, 1.0))
    logger = RecordingMeshcat(meshcat)
    system = FingertipColors(logger, PATHS)
    return meshcat, logger, system, system.CreateDefaultContext()


def test_forced_publish_sets_each_fingertip_to_its_state_colour(tips):
    meshcat, _, system, context = tips
    states = [FREE, CONTACT, GRASP, MISSED]
    system.GetInputPort("state_function").FixValue(context, states)
    system.ForcedPublish(context)
    assert system.object_paths == [f"{p}/<object>" for p in PATHS]
    for path, s in zip(system.object_paths, states):
        assert _packed_color(meshcat, path) == pytest.approx(STATE_COLORS[s])


def test_only_changed_fingertips_are_sent_again(tips):
    _, logger, system, context = tips
    port = system.GetInputPort("state_function")
    port.FixValue(context, [FREE] * 4)
    system.ForcedPublish(context)
    assert len(logger.live) == 4
    system.ForcedPublish(context)
    assert len(logger.live) == 4
    port.FixValue(context, [FREE, CONTACT, FREE, FREE])
    system.ForcedPublish(context)
    assert logger.live[4:] == [(f"{PATHS[1]}/<object>", "color", STATE_COLORS[CONTACT])]


def test_initialization_forgets_what_was_sent(tips):
    _, logger, system, context = tips
    system.GetInputPort("state_function").FixValue(context, [GRASP] * 4)
    system.ForcedPublish(context)
    system.ExecuteInitializationEvents(context)
    system.ForcedPublish(context)
    assert len(logger.live) == 8


def test_a_change_is_recorded_as_a_step_of_material_colour(tips):
    _, logger, system, context = tips
    port = system.GetInputPort("state_function")
    port.FixValue(context, [FREE] * 4)
    system.ForcedPublish(context)
    assert logger.keyframes == [(0, f"{p}/<object>", "material.color", STATE_COLORS[FREE][:3])
                                for p in PATHS]
    context.SetTime(1.0)
    port.FixValue(context, [FREE, FREE, FREE, MISSED])
    system.ForcedPublish(context)
    frame = logger.animation.frame(1.0)
    assert frame > 1
    path = f"{PATHS[3]}/<object>"
    assert logger.keyframes[4:] == [(frame - 1, path, "material.color", STATE_COLORS[FREE][:3]),
                                    (frame, path, "material.color", STATE_COLORS[MISSED][:3])]


def test_periodic_publish_follows_the_state_function_in_a_simulation(tips):
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    meshcat, _, _, _ = tips
    builder = DiagramBuilder()
    source = builder.AddSystem(ConstantVectorSource(np.array([CONTACT, GRASP, MISSED, FREE],
                                                             dtype=float)))
    colors = builder.AddSystem(FingertipColors(meshcat, PATHS, period=0.02))
    builder.Connect(source.get_output_port(), colors.GetInputPort("state_function"))
    Simulator(builder.Build()).AdvanceTo(0.05)
    assert _packed_color(meshcat, f"{PATHS[2]}/<object>") == pytest.approx(STATE_COLORS[MISSED])
