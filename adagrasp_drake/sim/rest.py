"""How still an object rests on the table: a check of contact parameters and mesh resolution."""

from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from adagrasp_drake.sim.scene import SceneConfig, add_scene


@dataclass(frozen=True)
class RestDrift:
    """Horizontal creep (m) after settling, and the final height of the object origin above
    the origin of its placement (m; for an upright object, how far it sank into the table)."""

    horizontal: float
    height_change: float


def rest_drift(config: SceneConfig, *, rpy=None, settle_s: float = 0.3,
               duration_s: float = 1.0) -> RestDrift:
    """Simulate the object of ``config`` alone on the table; measure its creep.

    ``rpy`` (rad) turns the object about its bounding-box centre before it is put down (only a
    sphere rests turned). The creep is measured from ``settle_s`` to ``settle_s + duration_s``.
    """
    builder = DiagramBuilder()
    scene = add_scene(builder, config, robot=False)
    X_WO = scene.X_WO_true
    if rpy is not None:
        R = RollPitchYaw(*rpy).ToRotationMatrix()
        centre = np.array([0.0, 0.0, scene.object_model.height / 2])
        X_WO = RigidTransform(R, X_WO.translation() + centre - R.multiply(centre))
        scene.plant.SetDefaultFloatingBaseBodyPose(scene.object_body, X_WO)
    simulator = Simulator(builder.Build())
    context = scene.plant.GetMyContextFromRoot(simulator.get_mutable_context())
    simulator.AdvanceTo(settle_s)
    settled = scene.object_body.EvalPoseInWorld(context).translation().copy()
    simulator.AdvanceTo(settle_s + duration_s)
    final = scene.object_body.EvalPoseInWorld(context).translation()
    return RestDrift(float(np.linalg.norm((final - settled)[:2])),
                     float(final[2] - X_WO.translation()[2]))
