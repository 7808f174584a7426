"""TactileSensor: the five fingertip skins, read from the plant's contact results.

One system for all fingertips scans ``contact_results`` once per update (scanning it in several
systems is the costly part). Like the paper's fingertip sensor it measures in each fingertip's own
frame F (``{finger}_tip``): whether the fingertip touches the object, where (the centroid of the
contact patch, on the pressed skin), the contact normal (the skin's own normal there, from the
fingertip capsule's axis towards the contact point, as a tactile fingertip of known shape reports
it; not the force direction, which friction tilts), the normal force and the total force. Forces
from anything but the object (table, another object) are reported apart, as is the force the object
receives from hand bodies other than the fingertips (palm, finger links). Measurements are discrete
state, refreshed every ``period`` seconds, so the outputs are what a sampled sensor would give. A
dead fingertip sensor (an injected fault) reads zero in every field, whatever its fingertip touches.
A measurement with one fingertip on the object and one on the table costs about 0.2 ms of Python
(``benchmarks/bench_controller.py`` on this 2-core machine, under load).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import SceneGraph
from pydrake.math import RigidTransform
from pydrake.multibody.plant import ContactResults, MultibodyPlant
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

from adagrasp_drake.robot import hand

FINGER_FIELDS = (("in_contact", 1), ("p_FC", 3), ("n_F", 3), ("f_F", 3), ("normal_force", 1),
                 ("total_force", 1), ("other_force", 1))
"""Per-finger measurement layout: name and size. Positions in m, forces in N, frame F."""
_PER_FINGER = sum(size for _, size in FINGER_FIELDS)
_SLICES = {name: slice(start, start + size) for (name, size), start in
           zip(FINGER_FIELDS, np.cumsum([0] + [size for _, size in FINGER_FIELDS]))}
"""Where each field sits in a finger's row of the measurement vector."""
_AT = {name: int(s.start) for name, s in _SLICES.items()}
PERIOD = 0.002
"""The sensor's default sample period, s."""
ON_THRESHOLD = 0.02
"""The default normal force from which a fingertip reports a touch, N."""
NOISE_STREAM = 1
"""Key of the tactile noise's random stream (with the seed and the sample number); the
estimator's encoder noise has its own (:data:`adagrasp_drake.systems.pose_estimator.
NOISE_STREAM`)."""


@dataclass(frozen=True)
class TactileNoise:
    """Gaussian measurement noise: contact location along the skin (m) and force (N), seeded."""

    location_sigma: float = 0.0
    force_sigma: float = 0.0
    seed: int = 0

    def __post_init__(self):
        for field in ("location_sigma", "force_sigma"):
            value = getattr(self, field)
            if not np.isfinite(value) or value < 0:
                raise ValueError(
                    f"tactile noise {field} must be a finite number >= 0, got {value!r}"
                )


@dataclass
class _Touch:
    """Accumulated contact of one fingertip with the object, world frame."""

    force: np.ndarray
    vector_area: np.ndarray
    weighted_point: np.ndarray
    weight: float

    @classmethod
    def empty(cls) -> _Touch:
        return cls(np.zeros(3), np.zeros(3), np.zeros(3), 0.0)


class _Kinds:
    """What each geometry and body of the plant is, for the sensor: built once, at construction."""

    def __init__(self, plant: MultibodyPlant, scene_graph: SceneGraph, fingers, object_bodies):
        self.finger_of_body = {}
        for i, finger in enumerate(fingers):
            body = plant.GetBodyByName(hand.FingerNames(finger).fingertip_body)
            self.finger_of_body[int(body.index())] = i
        hand_instances = {plant.get_body(BodyIndex(b)).model_instance()
                          for b in self.finger_of_body}
        self.object_bodies = {int(b.index()) if hasattr(b, "index") else int(b)
                              for b in object_bodies}
        self.hand_bodies = {
            int(b) for m in hand_instances for b in plant.GetBodyIndices(m)
            if int(b) not in self.finger_of_body
        }
        inspector = scene_graph.model_inspector()
        self.body_of_geometry = {}
        for geometry in inspector.GetAllGeometryIds():
            body = plant.GetBodyFromFrameId(inspector.GetFrameId(geometry))
            if body is not None:
                self.body_of_geometry[geometry] = int(body.index())
        # Each fingertip skin's spine (the capsule's axis segment) in the fingertip frame F.
        self.spine_F = []
        for finger in fingers:
            names = hand.FingerNames(finger)
            body = plant.GetBodyByName(names.fingertip_body)
            X_FB = plant.GetFrameByName(names.tip_frame).GetFixedPoseInBodyFrame().inverse()
            geometry = plant.GetCollisionGeometriesForBody(body)
            skin = next(g for g in geometry
                        if inspector.GetName(g).endswith(names.fingertip_geometry))
            capsule = inspector.GetShape(skin)
            X_BG = inspector.GetPoseInFrame(skin)
            half = 0.5 * capsule.length()
            X_FG = X_FB.multiply(X_BG)
            self.spine_F.append((np.asarray(X_FG.multiply([0.0, 0.0, -half]), float),
                                 np.asarray(X_FG.multiply([0.0, 0.0, half]), float)))


def _skin_normal(R_WF: np.ndarray, p_WF: np.ndarray, spine_F, p_W: np.ndarray) -> np.ndarray:
    """The fingertip skin's outward normal (world) at the contact point ``p_W``: from the nearest
    point of the capsule's axis (``spine_F``, two points in F) towards it, as a tactile fingertip
    of known shape reports it. ``R_WF``, ``p_WF``: the fingertip frame's pose."""
    a, b = spine_F
    p = R_WF.T @ (p_W - p_WF)
    u = b - a
    t = min(max(float(np.dot(p - a, u) / np.dot(u, u)), 0.0), 1.0)
    n = p - (a + t * u)
    return R_WF @ (n / max(math.sqrt(float(n @ n)), 1e-300))


def measure(contact_results: ContactResults, X_WF: list[RigidTransform], kinds: _Kinds,
            noise: TactileNoise, rng: np.random.Generator | None,
            on_threshold: float) -> np.ndarray:
    """The sensor's measurement vector from one ``ContactResults`` (layout: ``FINGER_FIELDS``
    per finger, then the object's force from non-fingertip hand bodies, N). ``rng`` draws the
    noise; None when ``noise`` is zero (making a generator costs more than a noise-free
    reading)."""
    n_fingers = len(X_WF)
    poses = {}  # finger: (R_WF, p_WF), for the fingers touching the object
    touches = {}  # finger: its _Touch, for the fingers touching the object
    other = [0.0] * n_fingers
    hand_on_object = 0.0

    def pose(finger):
        if finger not in poses:
            poses[finger] = (X_WF[finger].rotation().matrix(), X_WF[finger].translation())
        return poses[finger]

    def classify(body):
        if body in kinds.finger_of_body:
            return "tip", kinds.finger_of_body[body]
        if body in kinds.object_bodies:
            return "object", None
        if body in kinds.hand_bodies:
            return "hand", None
        return "other", None

    def record(kind_a, finger_a, kind_b, force_on_a, normal_into_a, point, weight):
        nonlocal hand_on_object
        if kind_a == "tip" and kind_b == "object":
            t = touches.setdefault(finger_a, _Touch.empty())
            t.force += force_on_a
            t.vector_area += weight * normal_into_a
            t.weighted_point += weight * point
            t.weight += weight
        elif kind_a == "tip":
            other[finger_a] += math.sqrt(force_on_a @ force_on_a)
        elif kind_a == "hand" and kind_b == "object":
            hand_on_object += math.sqrt(force_on_a @ force_on_a)

    hydro_pairs = set()
    for i in range(contact_results.num_hydroelastic_contacts()):
        info = contact_results.hydroelastic_contact_info(i)
        surface = info.contact_surface()
        body_m = kinds.body_of_geometry[surface.id_M()]
        body_n = kinds.body_of_geometry[surface.id_N()]
        kind_m, finger_m = classify(body_m)
        kind_n, finger_n = classify(body_n)
        if "tip" not in (kind_m, kind_n) and "hand" not in (kind_m, kind_n):
            continue
        F_M = np.asarray(info.F_Ac_W().translational())
        area = surface.total_area()
        n_into_M = np.zeros(3)
        centroid = np.asarray(surface.centroid())
        if {kind_m, kind_n} == {"tip", "object"}:
            finger = finger_m if kind_m == "tip" else finger_n
            into_object = _skin_normal(*pose(finger), kinds.spine_F[finger], centroid)
            n_into_M = -into_object if kind_m == "tip" else into_object
        record(kind_m, finger_m, kind_n, F_M, n_into_M, centroid, area)
        record(kind_n, finger_n, kind_m, -F_M, -n_into_M, centroid, area)
        hydro_pairs.add((body_m, body_n))
        hydro_pairs.add((body_n, body_m))
    for i in range(contact_results.num_point_pair_contacts()):
        info = contact_results.point_pair_contact_info(i)
        body_a, body_b = int(info.bodyA_index()), int(info.bodyB_index())
        if (body_a, body_b) in hydro_pairs:
            continue
        kind_a, finger_a = classify(body_a)
        kind_b, finger_b = classify(body_b)
        F_B = np.asarray(info.contact_force())
        n_BA = np.asarray(info.point_pair().nhat_BA_W)  # from B towards A
        point = np.asarray(info.contact_point())
        record(kind_a, finger_a, kind_b, -F_B, n_BA, point, 1.0)
        record(kind_b, finger_b, kind_a, F_B, -n_BA, point, 1.0)

    out = np.zeros(n_fingers * _PER_FINGER + 1)
    for i in range(n_fingers):
        row = i * _PER_FINGER
        noisy_other = other[i] + (rng.normal(0.0, noise.force_sigma) if noise.force_sigma else 0.0)
        out[row + _AT["other_force"]] = max(noisy_other, 0.0)
        touch = touches.get(i)
        if touch is None or touch.weight == 0.0:
            continue
        R_WF, p_WF = pose(i)
        R_FW = R_WF.T
        n_W = touch.vector_area / math.sqrt(touch.vector_area @ touch.vector_area)
        n_F = R_FW @ n_W
        p_F = R_FW @ (touch.weighted_point / touch.weight - p_WF)
        if noise.location_sigma:
            step = rng.normal(0.0, noise.location_sigma, 3)
            p_F = p_F + step - np.dot(step, n_F) * n_F  # a skin errs along itself
        f_F = R_FW @ touch.force
        normal_force = float(np.dot(touch.force, n_W))
        total_force = math.sqrt(touch.force @ touch.force)
        if noise.force_sigma:
            f_F = f_F + rng.normal(0.0, noise.force_sigma, 3)
            normal_force += rng.normal(0.0, noise.force_sigma)
            total_force = max(total_force + rng.normal(0.0, noise.force_sigma), 0.0)
        out[row + _AT["in_contact"]] = 1.0 if normal_force >= on_threshold else 0.0
        for name, value in (("p_FC", p_F), ("n_F", n_F), ("f_F", f_F)):
            out[row + _AT[name]:row + _AT[name] + 3] = value
        out[row + _AT["normal_force"]] = normal_force
        out[row + _AT["total_force"]] = total_force
    out[-1] = hand_on_object
    return out


class TactileSensor(LeafSystem):
    """Fingertip skins of all fingers (see the module docstring).

    Inputs: ``contact_results`` (the plant's), ``body_poses`` (the plant's). Outputs, one entry
    per finger in ``fingers`` order: ``in_contact`` (0/1), ``p_FC`` (3 each, m), ``n_F`` (3 each,
    unit, pointing from the object into the fingertip), ``f_F`` (3 each, N, force on the
    fingertip), ``normal_force`` (N, ``f·n``, positive when pressing), ``total_force`` (N),
    ``other_force`` (N, from anything but the object); and ``hand_object_force`` (1, N, the
    object's contact force from palm and finger links). The fingers in ``dead_fingers`` report
    zeros. Raises ValueError for a bad period or threshold, or a dead finger not in ``fingers``.
    """

    def __init__(self, plant: MultibodyPlant, scene_graph: SceneGraph, object_bodies, *,
                 fingers=hand.FINGERS, period: float = PERIOD,
                 noise: TactileNoise = TactileNoise(), on_threshold: float = ON_THRESHOLD,
                 dead_fingers=()):
        super().__init__()
        if not np.isfinite(period) or period <= 0:
            raise ValueError(f"tactile period must be > 0 s, got {period!r}")
        if not np.isfinite(on_threshold) or on_threshold < 0:
            raise ValueError(f"tactile on_threshold must be >= 0 N, got {on_threshold!r}")
        self._fingers = tuple(fingers)
        unknown = [f for f in dead_fingers if f not in self._fingers]
        if unknown:
            raise ValueError(f"tactile dead_fingers must be among {self._fingers}, got {unknown}")
        self._dead = np.zeros(len(self._fingers) * _PER_FINGER + 1, dtype=bool)
        for finger in dead_fingers:
            i = self._fingers.index(finger)
            self._dead[i * _PER_FINGER:(i + 1) * _PER_FINGER] = True
        self._kinds = _Kinds(plant, scene_graph, self._fingers, object_bodies)
        self._noise = noise
        self._on_threshold = on_threshold
        self._tip_bodies = [plant.GetBodyByName(hand.FingerNames(f).fingertip_body).index()
                            for f in self._fingers]
        self._X_BF = [plant.GetFrameByName(hand.FingerNames(f).tip_frame)
                      .GetFixedPoseInBodyFrame() for f in self._fingers]
        self._contact_port = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults()))
        self._poses_port = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()]))
        n = len(self._fingers)
        size = n * _PER_FINGER + 1
        self._state = self.DeclareDiscreteState(size + 1)  # + the update counter (noise seed)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        for name, width in FINGER_FIELDS:
            self.DeclareVectorOutputPort(name, n * width, self._slicer(_SLICES[name]),
                                         prerequisites_of_calc={self.xd_ticket()})
        self.DeclareVectorOutputPort(
            "hand_object_force", 1,
            lambda context, out: out.SetAtIndex(0, context.get_discrete_state(self._state)
                                                .get_value()[size - 1]),
            prerequisites_of_calc={self.xd_ticket()})

    @property
    def fingers(self) -> tuple[str, ...]:
        return self._fingers

    def _slicer(self, field: slice):
        def calc(context: Context, out: BasicVector) -> None:
            x = context.get_discrete_state(self._state).get_value()
            rows = x[:len(self._fingers) * _PER_FINGER].reshape(len(self._fingers), _PER_FINGER)
            out.SetFromVector(rows[:, field].reshape(-1))
        return calc

    def _update(self, context: Context, state: DiscreteValues) -> None:
        x = context.get_discrete_state(self._state).get_value()
        step = int(x[-1])
        poses = self._poses_port.Eval(context)
        X_WF = [poses[int(b)].multiply(X) for b, X in zip(self._tip_bodies, self._X_BF)]
        noisy = self._noise.location_sigma or self._noise.force_sigma
        rng = np.random.default_rng([self._noise.seed, NOISE_STREAM, step]) if noisy else None
        reading = measure(self._contact_port.Eval(context), X_WF, self._kinds, self._noise, rng,
                          self._on_threshold)
        reading[self._dead] = 0.0
        state.get_mutable_vector(self._state).SetFromVector(np.append(reading, step + 1))


def connect_tactile_sensor(builder, plant: MultibodyPlant, sensor: TactileSensor) -> None:
    """Wire the plant's contact results and body poses into ``sensor``."""
    builder.Connect(plant.get_contact_results_output_port(),
                    sensor.GetInputPort("contact_results"))
    builder.Connect(plant.get_body_poses_output_port(), sensor.GetInputPort("body_poses"))
