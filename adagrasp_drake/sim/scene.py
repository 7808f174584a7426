"""The simulated scene: arm, hand, table and one object in a hydroelastic MultibodyPlant.

:class:`SceneConfig` is the typed scene (loaded from YAML with ``yaml_load_typed``; its
``plant:`` is Drake's own ``MultibodyPlantConfig``);
:func:`add_scene` parses the shipped models offline into a ``MultibodyPlant`` + ``SceneGraph`` in a
``DiagramBuilder``, with the arm welded at the world origin in front of the table, the hand on the
arm's flange and the object at its *true* pose. The strategy never reads that pose; it is here
because the simulator must put the object somewhere.
"""


import math
import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from pydrake.geometry import ProximityProperties, RoleAssign, SceneGraph
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.parsing import Parser
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import DiagramBuilder

from adagrasp_drake import objects

from adagrasp_drake.objects import materials

from adagrasp_drake.paths import PACKAGE_NAME, make_parser
from adagrasp_drake.sim.config_data import ByPlainData
from adagrasp_drake.objects.pose import PoseError, true_object_pose

ARM_URL = f"package://{PACKAGE_NAME}/arm/arm.sdf"
HAND_URL = f"package://{PACKAGE_NAME}/hand/hand.sdf"
TABLE_URL = f"package://{PACKAGE_NAME}/table/table.sdf"

CONTACT_APPROXIMATIONS = ("sap", "lagged", "similar")
"""SAP-family solvers only: the implicit PD position loop and ``drake:mimic`` need them."""
CONTACT_MODELS = ("hydroelastic_with_fallback", "hydroelastic", "point")
CONTACT_SURFACES = ("polygon", "triangle")
MAX_TIME_STEP = 0.005
"""Largest plant time step accepted, s (2 ms already shifts the grasp measurably)."""


@dataclass
class PoseErrorConfig:
    """The object's pose error as typed in a scenario: millimetres and degrees."""

    dx_mm: float = 0.0
    dy_mm: float = 0.0
    dtheta_deg: float = 0.0


def plant_config(time_step: float = 0.001) -> MultibodyPlantConfig:
    """Drake's plant settings as this package runs them: a discrete plant stepped every
    ``time_step`` s with the SAP solver, hydroelastic contact (point contact where a pair has no
    hydroelastic geometry), and output ports computed from the current state (not sampled)."""
    return MultibodyPlantConfig(time_step=time_step, discrete_contact_approximation="sap",
                                contact_model="hydroelastic_with_fallback",
                                use_sampled_output_ports=False)


def check_plant_config(config: MultibodyPlantConfig) -> None:
    """Raise ValueError naming the field (``plant.time_step``) of a setting this package cannot
    simulate with; Drake's own names and values otherwise."""
    if not (isinstance(config.time_step, (int, float)) and 0 < config.time_step <= MAX_TIME_STEP):
        raise ValueError(f"plant.time_step must be in (0, {MAX_TIME_STEP}] s (a discrete plant), "
                         f"got {config.time_step!r}")
    for name, allowed in (("discrete_contact_approximation", CONTACT_APPROXIMATIONS),
                          ("contact_model", CONTACT_MODELS),
                          ("contact_surface_representation", CONTACT_SURFACES)):
        if getattr(config, name) not in allowed:
            raise ValueError(f"plant.{name} must be one of {', '.join(allowed)}, got "
                             f"{getattr(config, name)!r}")
    for name in ("penetration_allowance", "stiction_tolerance"):
        value = getattr(config, name)
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"plant.{name} must be a finite number > 0, got {value!r}")
    if not (math.isfinite(config.sap_near_rigid_threshold)
            and config.sap_near_rigid_threshold >= 0):
        raise ValueError(f"plant.sap_near_rigid_threshold must be a finite number >= 0, got "
                         f"{config.sap_near_rigid_threshold!r}")


@dataclass
class LayoutConfig:
    """Where things stand: ``table_xyz_mm`` places the table-top frame T in the world (the arm
    base is the world origin); ``object_xy_mm`` / ``object_yaw_deg`` give the nominal object pose
    X_TO on the table (where the strategy believes the object is)."""

    table_xyz_mm: list[float] = field(default_factory=lambda: [600.0, 0.0, 0.0])
    object_xy_mm: list[float] = field(default_factory=lambda: [0.0, 0.0])
    object_yaw_deg: float = 0.0

    def check(self) -> None:
        """Raise ValueError naming the field (``layout.object_xy_mm``) that is out of range."""
        for name, value, size in (("table_xyz_mm", self.table_xyz_mm, 3),
                                  ("object_xy_mm", self.object_xy_mm, 2),
                                  ("object_yaw_deg", [self.object_yaw_deg], 1)):
            arr = np.asarray(value, dtype=float)
            if arr.shape != (size,) or not np.all(np.isfinite(arr)):
                raise ValueError(f"layout.{name} must be {size} finite number(s), got {value!r}")
        if np.max(np.abs(self.object_xy_mm)) > 300.0:
            raise ValueError(f"layout.object_xy_mm must lie on the table, within ±300 mm, got "
                             f"{self.object_xy_mm!r}")


@dataclass(eq=False)
class SceneConfig(ByPlainData):
    """A scene: the object, its pose error, Drake's plant settings (``plant:``, a
    ``MultibodyPlantConfig``) and where things stand (``layout:``)."""

    object: str = "sphere_d72"
    pose_error: PoseErrorConfig = field(default_factory=PoseErrorConfig)
    plant: MultibodyPlantConfig = field(default_factory=plant_config)
    layout: LayoutConfig = field(default_factory=LayoutConfig)

    def validated(self) -> tuple[objects.ObjectModel, PoseError]:
        """Check every field; return the object model and the SI pose error, or raise ValueError."""
        obj = objects.get(self.object)
        check_plant_config(self.plant)
        self.layout.check()
        e = self.pose_error
        error = PoseError.from_user(e.dx_mm, e.dy_mm, e.dtheta_deg).validate(obj)
        return obj, error


@dataclass
class Scene:
    """What :func:`add_scene` built: the plant, its named instances and the poses it used."""

    config: SceneConfig
    plant: MultibodyPlant
    scene_graph: SceneGraph
    object_model: objects.ObjectModel
    pose_error: PoseError
    arm: ModelInstanceIndex | None
    hand: ModelInstanceIndex | None
    table: ModelInstanceIndex
    object_instance: ModelInstanceIndex
    X_WT: RigidTransform
    X_TO_nominal: RigidTransform

    @property
    def X_WO_nominal(self) -> RigidTransform:
        """Where the strategy believes the object is."""
        return self.X_WT.multiply(self.X_TO_nominal)

    @property
    def X_WO_true(self) -> RigidTransform:
        """Where the simulator puts it (never read by the strategy)."""
        return true_object_pose(self.X_WT, self.X_TO_nominal, self.pose_error)

    @property
    def object_body(self):
        return self.plant.GetBodyByName("object", self.object_instance)


def _add_object(parser: Parser, obj: objects.ObjectModel) -> ModelInstanceIndex:
    if obj in objects.catalog():
        return parser.AddModels(url=f"package://{PACKAGE_NAME}/objects/{obj.name}.sdf")[0]
    # An object outside the catalog (parsed from its name, or a catalog object's real twin with
    # faults): write its model where the parser can read the mesh next to the SDF. It stays in
    # the temp folder: Meshcat reads the mesh when it draws.
    folder = Path(tempfile.mkdtemp(prefix="adagrasp_object_"))
    objects.write_model_files(folder, [obj])
    return parser.AddModels(str(folder / f"{obj.name}.sdf"))[0]


def _set_table_friction(plant: MultibodyPlant, scene_graph: SceneGraph,
                        table: ModelInstanceIndex, mu: float) -> None:
    """Give the table top the friction that makes object-table friction the object's own."""
    inspector = scene_graph.model_inspector()
    body = plant.GetBodyByName("table", table)
    for geometry_id in plant.GetCollisionGeometriesForBody(body):
        props = ProximityProperties(inspector.GetProximityProperties(geometry_id))
        props.UpdateProperty("material", "coulomb_friction", CoulombFriction(mu, mu))
        scene_graph.AssignRole(plant.get_source_id(), geometry_id, props, RoleAssign.kReplace)


def real_object(obj: objects.ObjectModel, *, mass_scale: float = 1.0,
                friction_scale: float = 1.0) -> objects.ObjectModel:
    """The object the plant simulates for the model ``obj``: its density (so its mass and inertia)
    times ``mass_scale`` and both its friction coefficients (fingertip, table) times
    ``friction_scale``; ``obj`` itself when both are 1."""
    if mass_scale == 1.0 and friction_scale == 1.0:
        return obj
    return replace(obj, density=obj.density * mass_scale,
                   friction_fingertip=obj.friction_fingertip * friction_scale,
                   friction_table=obj.friction_table * friction_scale)


def add_scene(builder: DiagramBuilder, config: SceneConfig, *, robot: bool = True,
              mass_scale: float = 1.0, friction_scale: float = 1.0) -> Scene:
    """Add the finalized plant and scene graph of ``config`` to ``builder``.

    ``robot=False`` leaves out the arm and hand (a table-and-object scene, used to test how
    objects rest). ``mass_scale`` and ``friction_scale`` make the simulated object differ from
    its model (:func:`real_object`); the scene's ``object_model`` stays the model, the one the
    strategy knows. Raises ``ValueError`` for any invalid field of ``config``.
    """
    obj, error = config.validated()
    simulated = real_object(obj, mass_scale=mass_scale, friction_scale=friction_scale)
    plant, scene_graph = AddMultibodyPlant(config.plant, builder)
    parser = make_parser(plant)

    arm = hand_instance = None
    if robot:
        arm = parser.AddModels(url=ARM_URL)[0]
        hand_instance = parser.AddModels(url=HAND_URL)[0]
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("arm_link_0", arm))
        plant.WeldFrames(plant.GetFrameByName("arm_flange", arm),
                         plant.GetFrameByName("palm_flange", hand_instance))

    table = parser.AddModels(url=TABLE_URL)[0]
    X_WT = RigidTransform(np.asarray(config.layout.table_xyz_mm, dtype=float) / 1000.0)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("table_top", table), X_WT)
    _set_table_friction(plant, scene_graph, table, materials.table_geometry_friction(simulated))

    object_instance = _add_object(parser, simulated)
    plant.Finalize()

    X_TO_nominal = RigidTransform(
        RotationMatrix.MakeZRotation(math.radians(config.layout.object_yaw_deg)),
        [config.layout.object_xy_mm[0] / 1000.0, config.layout.object_xy_mm[1] / 1000.0, 0.0],
    )
    scene = Scene(config, plant, scene_graph, obj, error, arm, hand_instance, table,
                  object_instance, X_WT, X_TO_nominal)
    plant.SetDefaultFloatingBaseBodyPose(scene.object_body, scene.X_WO_true)
    return scene
