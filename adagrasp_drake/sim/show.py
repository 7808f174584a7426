"""The scene-showing job: the open hand held over the object by the arm, simulated and drawn.

Until the grasping strategy exists this is the package's main job (``adagrasp show``). The arm pose
comes from inverse kinematics on the object's *nominal* pose, as a strategy would compute it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder

from adagrasp_drake.robot import hand
from adagrasp_drake.robot.arm_ik import palm_over_object, solve_palm_pose
from adagrasp_drake.sim.actuation import (
    add_gravity_feedforward,
    add_position_hold,
    set_default_joint_positions,
)
from adagrasp_drake.sim.scene import Scene, SceneConfig, add_scene
from adagrasp_drake.sim.visualization import Visualization, add_visualization

OPEN_HAND = {"abduction": 0.0, "proximal": 0.15, "middle": 0.15}
"""Joint angles of the open hand, rad, the same for every finger."""


def open_hand_positions() -> dict[str, float]:
    """The 15 actuated finger joints of the open hand, by name (rad)."""
    return {
        joint: OPEN_HAND[joint.split("_", 1)[1]]
        for f in hand.FINGERS
        for joint in hand.FingerNames(f).actuated_joints
    }


@dataclass
class HoldingScene:
    """A built diagram whose robot holds the open hand over the object."""

    diagram: Diagram
    scene: Scene
    arm_q: dict[str, float]
    finger_q: dict[str, float]
    visualization: Visualization | None


def build_holding_scene(config: SceneConfig, meshcat: Meshcat | None = None) -> HoldingScene:
    """Build the scene with gravity feed-forward and both position loops holding still.

    Raises ``ValueError`` for a bad ``config`` and ``ArmIKError`` when the arm cannot reach.
    """
    builder = DiagramBuilder()
    scene = add_scene(builder, config)
    plant = scene.plant
    finger_q = open_hand_positions()
    set_default_joint_positions(plant, finger_q)
    X_WP = palm_over_object(scene.X_WO_nominal, scene.object_model.height)
    arm_q = solve_palm_pose(plant, plant.CreateDefaultContext(), X_WP)
    set_default_joint_positions(plant, arm_q)
    add_gravity_feedforward(builder, scene)
    add_position_hold(builder, scene, arm_q, finger_q)
    visualization = add_visualization(builder, scene, meshcat) if meshcat is not None else None
    return HoldingScene(builder.Build(), scene, arm_q, finger_q, visualization)


@dataclass
class ShowResult:
    """What a show run measured: durations (s), object drift (m), the replay written."""

    simulated_s: float
    wall_s: float
    object_drift_m: float
    replay: Path | None

    @property
    def real_time_factor(self) -> float:
        return self.simulated_s / self.wall_s if self.wall_s > 0 else float("inf")


def show(config: SceneConfig, *, duration: float = 1.0, meshcat: Meshcat | None = None,
         html: str | Path | None = None, realtime_rate: float = 0.0) -> ShowResult:
    """Simulate the held open hand over the object for ``duration`` s.

    With ``html``, ``meshcat`` is recorded and the replay written there (only after the run
    succeeded, so no partial file is left). ``realtime_rate`` > 0 paces a live view.
    """
    if not np.isfinite(duration) or duration <= 0:
        raise ValueError(f"duration must be a finite number > 0 s, got {duration!r}")
    held = build_holding_scene(config, meshcat)
    simulator = Simulator(held.diagram)
    simulator.set_target_realtime_rate(realtime_rate)
    context = simulator.get_mutable_context()
    plant_context = held.scene.plant.GetMyContextFromRoot(context)
    body = held.scene.object_body
    start = body.EvalPoseInWorld(plant_context).translation().copy()
    if held.visualization is not None and html is not None:
        held.visualization.start_recording()
    simulator.Initialize()
    wall = time.perf_counter()
    simulator.AdvanceTo(duration)
    wall = time.perf_counter() - wall
    drift = float(np.linalg.norm(body.EvalPoseInWorld(plant_context).translation() - start))
    replay = None
    if held.visualization is not None and html is not None:
        replay = held.visualization.save_replay(html)
    return ShowResult(duration, wall, drift, replay)
