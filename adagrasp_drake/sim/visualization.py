"""Meshcat: a live view on localhost, or a recording saved as one self-contained HTML replay.

The view draws the illustration geometry, the contact forces (Drake's ContactVisualizer: per
hydroelastic contact a red force arrow, 40 N per m, and a blue moment arrow, 10 N·m per m) and,
in a grasp diagram, each fingertip in the colour of its finger's state function
(:mod:`adagrasp_drake.systems.fingertip_colors`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from pydrake.geometry import (
    GeometryId,
    Meshcat,
    MeshcatParams,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Role,
    SceneGraphInspector,
)
from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams
from pydrake.systems.framework import DiagramBuilder, OutputPort

from adagrasp_drake.robot import hand
from adagrasp_drake.sim.scene import Scene
from adagrasp_drake.systems.fingertip_colors import FingertipColors

ILLUSTRATION_PREFIX = "illustration"
"""Where under /drake the illustration geometry is drawn."""


def start_meshcat(port: int | None = None) -> Meshcat:
    """A Meshcat server bound to localhost only (Drake's default listens on every interface)."""
    return Meshcat(MeshcatParams(host="localhost", port=port))


@dataclass
class Visualization:
    """The visualizers :func:`add_visualization` added, for recording and saving."""

    meshcat: Meshcat
    illustration: MeshcatVisualizer
    contacts: ContactVisualizer
    fingertips: FingertipColors | None = None

    def start_recording(self) -> None:
        self.illustration.StartRecording(set_transforms_while_recording=True)

    def save_replay(self, path: str | Path) -> Path:
        """Stop recording, publish the animation and write the standalone HTML replay."""
        self.illustration.StopRecording()
        self.illustration.PublishRecording()
        path = Path(path)
        path.write_text(self.meshcat.StaticHtml())
        return path


def illustration_path(inspector: SceneGraphInspector, geometry: GeometryId,
                      prefix: str = ILLUSTRATION_PREFIX) -> str:
    """The Meshcat path at which MeshcatVisualizer draws ``geometry``:
    ``/drake/<prefix>/<frame name>/<geometry name>``, each ``::`` scope a folder (so a fingertip's
    is ``/drake/illustration/hand/thumb_fingertip/hand/visual``)."""
    frame = inspector.GetName(inspector.GetFrameId(geometry))
    name = inspector.GetName(geometry)
    return "/".join(["/drake", prefix, *frame.split("::"), *name.split("::")])


def fingertip_paths(scene: Scene) -> list[str]:
    """The Meshcat paths of the five fingertips' illustration geometry, in ``hand.FINGERS``
    order. Raises ValueError unless each fingertip has exactly one."""
    plant = scene.plant
    inspector = scene.scene_graph.model_inspector()
    paths = []
    for finger in hand.FINGERS:
        body = plant.GetBodyByName(hand.FingerNames(finger).fingertip_body, scene.hand)
        geometries = inspector.GetGeometries(plant.GetBodyFrameIdOrThrow(body.index()),
                                             Role.kIllustration)
        if len(geometries) != 1:
            raise ValueError(f"fingertip {body.name()} has {len(geometries)} illustration "
                             "geometries; expected 1")
        paths.append(illustration_path(inspector, geometries[0]))
    return paths


def add_visualization(builder: DiagramBuilder, scene: Scene, meshcat: Meshcat,
                      finger_states: OutputPort | None = None) -> Visualization:
    """Draw the scene's illustration geometry and its contact forces in ``meshcat``; with
    ``finger_states`` (the five fingers' state functions in ``hand.FINGERS`` order, e.g. the
    HybridFingerController's ``state_function`` port), colour the fingertips by them.

    The camera looks at the object's nominal position from the front right, 0.9 m away.
    """
    target = scene.X_WO_nominal.translation() + [0.0, 0.0, 0.12]
    meshcat.SetCameraPose(target + [0.35, -0.75, 0.35], target)
    illustration = MeshcatVisualizer.AddToBuilder(
        builder, scene.scene_graph, meshcat,
        MeshcatVisualizerParams(role=Role.kIllustration, prefix=ILLUSTRATION_PREFIX))
    contacts = ContactVisualizer.AddToBuilder(
        builder, scene.plant, meshcat,
        ContactVisualizerParams(newtons_per_meter=40.0, newton_meters_per_meter=10.0))
    fingertips = None
    if finger_states is not None:
        fingertips = builder.AddNamedSystem("fingertip_colors",
                                            FingertipColors(meshcat, fingertip_paths(scene)))
        builder.Connect(finger_states, fingertips.GetInputPort("state_function"))
    return Visualization(meshcat, illustration, contacts, fingertips)
