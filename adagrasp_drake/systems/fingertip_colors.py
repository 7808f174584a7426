"""FingertipColors: each fingertip drawn in Meshcat in the colour of its finger's state function.

The colours (RGBA, 0-1; :data:`STATE_COLORS`): approach (``s = 0``) blue, the model's own fingertip
colour; contact (1) cyan; grasp (2) green; missed (-1, the finger reached the end of its approach
line, or left its workspace, without a touch) magenta. None is near the objects' orange
(:data:`adagrasp_drake.objects.OBJECT_RGBA`), so a fingertip never passes for the object.

The live view gets Meshcat's ``color`` property of the fingertip's object. The replay cannot use
that property: its animation binds each track to a property of the three.js mesh itself, and a mesh
has no ``color`` (its material has). So every change also goes into the Meshcat's recording as a
``material.color`` keyframe, with the old colour one frame before, so the replay switches instead
of blending. The keyframes are written whether or not Meshcat is recording (it has no query for
that); they only show in a recording that is published.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from pydrake.geometry import Meshcat
from pydrake.systems.framework import Context, EventStatus, LeafSystem

from adagrasp_drake.control.finger_control import CONTACT, FREE, GRASP, MISSED

STATE_COLORS = {
    FREE: (0.15, 0.45, 0.85, 1.0),
    CONTACT: (0.0, 0.85, 0.85, 1.0),
    GRASP: (0.1, 0.75, 0.15, 1.0),
    MISSED: (0.85, 0.1, 0.8, 1.0),
}
"""Fingertip colour (RGBA, 0-1) per state function value: approach blue, contact cyan, grasp
green, missed magenta."""

def state_color(s: float) -> tuple[float, float, float, float]:
    """The colour (RGBA, 0-1) of the state function value ``s`` (0 approach, 1 contact, 2 grasp,
    -1 missed; a float within 0.1 of one of them). Raises ValueError for any other value."""
    nearest = round(s) if math.isfinite(s) else None
    if nearest not in STATE_COLORS or abs(s - nearest) > 0.1:
        raise ValueError(f"state function value must be one of {sorted(STATE_COLORS)}, got {s!r}")
    return STATE_COLORS[nearest]


class FingertipColors(LeafSystem):
    """Colours the Meshcat geometry at ``paths[i]`` by the state function ``s_i`` (see the module
    docstring).

    Input: ``state_function`` (``len(paths)``, the HybridFingerController's). Every ``period``
    (s) and on a forced publish it sets the colour of each path whose state changed since it last
    did. It remembers what it sent in the system, not in the context: that is the state of the
    viewer outside the simulation, as in Drake's own MeshcatVisualizer; an initialization event
    forgets it, since MeshcatVisualizer draws the scene anew then. ``paths`` name the geometries as
    MeshcatVisualizer does (:func:`adagrasp_drake.sim.visualization.illustration_path`); their
    objects sit at ``path + "/<object>"``. Raises ValueError for no paths or a period outside (0, 1]
    s.
    """

    def __init__(self, meshcat: Meshcat, paths: Sequence[str], *, period: float = 0.04):
        super().__init__()
        if not paths:
            raise ValueError("FingertipColors needs at least one geometry path")
        if not (math.isfinite(period) and 0.0 < period <= 1.0):
            raise ValueError(f"fingertip colour period must be in (0, 1] s, got {period!r}")
        self._meshcat = meshcat
        self._objects = [f"{path}/<object>" for path in paths]
        self._shown: list[tuple | None] = [None] * len(paths)
        self._state_port = self.DeclareVectorInputPort("state_function", len(paths))
        self.DeclarePeriodicPublishEvent(period, 0.0, self._publish)
        self.DeclareForcedPublishEvent(self._publish)
        self.DeclareInitializationPublishEvent(self._forget)

    @property
    def object_paths(self) -> list[str]:
        """The Meshcat paths whose ``color`` this system sets."""
        return list(self._objects)

    def _forget(self, context: Context) -> EventStatus:
        self._shown = [None] * len(self._objects)
        return EventStatus.Succeeded()

    def _publish(self, context: Context) -> EventStatus:
        colors = [state_color(s) for s in self._state_port.Eval(context)]
        recording = self._meshcat.get_mutable_recording()
        frame = recording.frame(context.get_time())
        for i, (path, color) in enumerate(zip(self._objects, colors)):
            if color == self._shown[i]:
                continue
            self._meshcat.SetProperty(path, "color", list(color))
            if self._shown[i] is not None and frame > 0:
                recording.SetProperty(frame - 1, path, "material.color", list(self._shown[i][:3]))
            recording.SetProperty(frame, path, "material.color", list(color[:3]))
            self._shown[i] = color
        return EventStatus.Succeeded()
