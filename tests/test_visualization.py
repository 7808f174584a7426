"""The live view's wiring: the fingertips' Meshcat paths, and their colours in a grasp diagram."""

import struct

import pytest
from pydrake.systems.analysis import Simulator

from adagrasp_drake.robot import hand
from adagrasp_drake.sim.diagram import build_grasp_diagram
from adagrasp_drake.control.finger_control import FREE
from adagrasp_drake.sim.scenario import Scenario
from adagrasp_drake.systems.fingertip_colors import STATE_COLORS
from adagrasp_drake.sim.visualization import fingertip_paths, start_meshcat


@pytest.fixture(scope="module")
def drawn_grasp():
    """A grasp diagram drawn in a fresh Meshcat, initialized: (grasp diagram, meshcat)."""
    meshcat = start_meshcat()
    grasp = build_grasp_diagram(Scenario(strategy="force_coordination"), meshcat=meshcat)
    Simulator(grasp.diagram).Initialize()
    return grasp, meshcat


def test_fingertip_paths_are_where_meshcat_visualizer_draws_the_fingertips(drawn_grasp):
    grasp, meshcat = drawn_grasp
    paths = fingertip_paths(grasp.scene)
    assert paths == [f"/drake/illustration/hand/{f}_fingertip/hand/visual" for f in hand.FINGERS]
    assert all(meshcat.HasPath(p) for p in paths)
    assert not meshcat.HasPath("/drake/illustration/hand/thumb_fingertip/hand/no_such_visual")


def test_grasp_diagram_colours_each_fingertip_by_its_controller_state(drawn_grasp):
    grasp, meshcat = drawn_grasp
    colors = grasp.visualization.fingertips
    assert colors is not None
    assert grasp.diagram.GetSubsystemByName("fingertip_colors") is colors
    sources = [(system.get_name(), int(index))
               for (sink, _), (system, index) in grasp.diagram.connection_map().items()
               if sink.get_name() == "fingertip_colors"]
    assert sources == [("finger_controller",
                        int(grasp.controller.GetOutputPort("state_function").get_index()))]
    for path in colors.object_paths:
        packed = meshcat._GetPackedProperty(path, "color")
        assert struct.unpack(">xdxdxdxd", packed[-36:]) == pytest.approx(STATE_COLORS[FREE])

