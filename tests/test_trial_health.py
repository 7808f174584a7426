"""A simulation that fails ends the trial with ``simulation_failed``, never a traceback."""

import json

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from adagrasp_drake.sim import trial
from adagrasp_drake.sim.scenario import Scenario
from adagrasp_drake.sim.scene import SceneConfig, add_scene


@pytest.fixture(scope="module")
def plant_and_context():
    builder = DiagramBuilder()
    scene = add_scene(builder, SceneConfig())
    return scene.plant, scene.plant.CreateDefaultContext()


@pytest.fixture(scope="module")
def scene_and_context():
    builder = DiagramBuilder()
    scene = add_scene(builder, SceneConfig())
    diagram = builder.Build()
    return scene, diagram.CreateDefaultContext()


@pytest.mark.parametrize("sink_mm, problem", [(0.0, False), (10.0, False), (30.0, True)])
def test_an_object_sunk_into_the_table_beyond_the_bound_is_a_problem(scene_and_context, sink_mm,
                                                                     problem):
    scene, root = scene_and_context
    context = root.Clone()
    plant_context = scene.plant.GetMyMutableContextFromRoot(context)
    body = scene.object_body
    X = scene.plant.EvalBodyPoseInWorld(plant_context, body)
    X.set_translation(X.translation() - [0.0, 0.0, sink_mm / 1000.0])
    scene.plant.SetFreeBodyPose(plant_context, body, X)
    message = trial.penetration_problem(scene.scene_graph,
                                        scene.scene_graph.GetMyContextFromRoot(context))
    if problem:
        assert "sphere_d72::collision" in message and "overlap by 30." in message
        assert "more than 15 mm" in message
    else:
        assert message is None


def test_a_healthy_state_has_no_problem(plant_and_context):
    plant, context = plant_and_context
    assert trial.health_problem(plant, context) is None


def test_a_non_finite_state_is_a_problem(plant_and_context):
    plant, context = plant_and_context
    context = context.Clone()
    context.get_mutable_discrete_state_vector().SetAtIndex(3, np.nan)  # Set* refuses NaN
    assert "not finite" in trial.health_problem(plant, context)


def test_an_exploding_speed_is_a_problem(plant_and_context):
    plant, context = plant_and_context
    context = context.Clone()
    v = np.zeros(plant.num_velocities())
    v[-1] = 2 * trial.MAX_SPEED
    plant.SetVelocities(context, v)
    assert "blew up" in trial.health_problem(plant, context)


class FailingSimulator:
    """A Simulator whose run stops with a Drake-like error after 0.2 s simulated."""

    def __init__(self, diagram):
        self._simulator = Simulator(diagram)

    def __getattr__(self, name):
        return getattr(self._simulator, name)

    def AdvanceTo(self, t):
        self._simulator.AdvanceTo(min(t, 0.2))
        raise RuntimeError("SapSolver: the solver failed to converge\n(made up for the test)")


def test_a_failed_simulation_ends_the_trial_with_simulation_failed(monkeypatch):
    monkeypatch.setattr(trial, "Simulator", FailingSimulator)
    result, log = trial.run_trial(Scenario())
    assert not result.success
    assert result.failure_reason == "simulation_failed"
    assert any("SapSolver: the solver failed to converge (made up" in note for note in result.notes)
    assert result.sim_time_s == pytest.approx(0.2, abs=0.01)
    json.dumps(result.to_json(), allow_nan=False)


def test_an_object_that_starts_inside_the_open_hand_fails_the_set_up_not_the_strategy():
    scenario = Scenario(object="cuboid_50x50x100")
    scenario.pose_error.dx_mm, scenario.pose_error.dy_mm = 29.982, -19.287
    scenario.pose_error.dtheta_deg = -17.833
    result, _ = trial.run_trial(scenario.validate())
    assert (result.success, result.failure_reason) == (False, "start_overlap")
    note = next(n for n in result.notes if n.startswith("start overlap: "))
    assert "thumb_fingertip_collision" in note and "approach_height_mm" in note
    assert result.sim_time_s == 0.0  # exact: never simulated, the clock stays at its initial 0
    json.dumps(result.to_json(), allow_nan=False)
