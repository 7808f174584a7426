"""Planned grasps: where the palm goes and where each finger should touch the object.

A plan is made in the object frame O at zero pose error. For a set of candidate palm poses (from
above the object, or from the side for objects tall enough), every finger closes along its natural
flexion path until its rounded tip meets the object; that contact is the finger's expected point
``E_i``, the inward surface normal there its direction ``d_i``, and a point ``APPROACH_DISTANCE``
back along the normal the start ``I_i`` of its approach line. A candidate counts when the palm and
every start point stay clear of the object and the table, no finger link touches first, and the
thumb and at least two fingers touch. The plan is the candidate with the most negative Q-distance,
with the per-finger grasp forces ``F_g,i`` of :func:`adagrasp_drake.grasp.forces.grasp_forces`. All
points and directions below are in O, in metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Callable

import numpy as np
import yaml
from pydrake.math import RigidTransform, RotationMatrix

from adagrasp_drake import objects

from adagrasp_drake.robot import hand
from adagrasp_drake.grasp.forces import GraspForceError, grasp_forces
from adagrasp_drake.robot.finger_kinematics import FINGER
from adagrasp_drake.grasp.quality import q_distance

APPROACH_DISTANCES = (0.015, 0.010, 0.006, 0.004)
"""Candidate lengths of a finger's approach line before its expected contact, m (longest first;
curled fingers often cannot back out further along the surface normal within their workspace)."""
ABDUCTION_MARGIN = math.radians(5.0)
"""A planned abduction stays this far inside the joint limits, rad."""
CLOSINGS = tuple((np.radians(start), np.radians(end)) for start, end in (
    ([0.0, 0.0, 0.0], [0.0, 85.0, 65.0]),
    ([0.0, 0.0, 65.0], [0.0, 85.0, 65.0]),
    ([0.0, 0.0, 30.0], [0.0, 85.0, 65.0]),
    ([0.0, 0.0, 0.0], [0.0, 85.0, 30.0]),
    ([0.0, 0.0, 0.0], [0.0, 40.0, 65.0]),
))
"""A finger's closing paths, tried in turn: from a preshape (abduction, proximal, middle) to a
closed posture, linearly, rad. The first on which the fingertip capsule meets the object before
any link does is used."""
CLOSING_SAMPLES = 40
REFINE = 24
WINDOW = 4
"""Samples of a closing path before the touch that must be clear: the finger's start posture."""
CLEARANCE = 0.003
"""Required gap of the palm and the start points from the object and the table, m."""
MIN_FINGERS = 3


@dataclass(frozen=True)
class FingerPlan:
    """One finger of a plan: expected contact ``E``, inward direction ``d``, start ``I`` of the
    contact point's approach line (O, m); the finger's joint angles at ``E`` (rad), where its tip
    centre is then (``tip_at_contact``, O, m: the point the finger's kinematics track), and its
    grasp force ``force`` (N)."""

    finger: str
    E: np.ndarray
    d: np.ndarray
    I: np.ndarray
    q_contact: np.ndarray
    tip_at_contact: np.ndarray
    force: float = 0.0


@dataclass(frozen=True)
class GraspPlan:
    """A planned grasp of ``object_name``: palm pose ``X_OP``, fingers, quality ``dq`` (< 0 is
    force closure) at zero pose error, and how the palm approaches ("top" or "side")."""

    object_name: str
    approach: str
    X_OP: RigidTransform
    fingers: tuple[FingerPlan, ...]
    dq: float

    @property
    def finger_names(self) -> tuple[str, ...]:
        return tuple(f.finger for f in self.fingers)

    def finger(self, name: str) -> FingerPlan:
        for plan in self.fingers:
            if plan.finger == name:
                return plan
        raise ValueError(f"finger {name!r} is not used by the plan of {self.object_name}; "
                         f"it uses {self.finger_names}")

    def X_WP(self, X_WO_nominal: RigidTransform) -> RigidTransform:
        """The palm pose in the world for the object's nominal pose."""
        return X_WO_nominal.multiply(self.X_OP)


def grasp_quality(obj: objects.ObjectModel, points, inward_normals) -> float:
    """Q-distance of fingertip contacts on ``obj`` (O frame), with the object's own friction,
    centre of mass and torque scale 1/ρ."""
    return q_distance(points, inward_normals, obj.friction_fingertip, center=obj.p_OCm,
                      torque_scale=1.0 / obj.max_distance_from_com)


# --- candidates -------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Palm:
    """A candidate palm placement: the family, an orientation, and two offsets (m).

    "top": palm origin at ``height`` above the table, fingers down, turned by ``orientation`` about
    z_O and tilted by ``tilt`` about y_P; the object axis lies at ``(gx, gy)`` in P. "side": palm on
    the -x_O side, fingers along +x_O and stacked vertically (``flip`` turns them upside down), the
    axis at ``gx`` along x_P and ``depth`` along the fingers, the grasp at ``height`` above the
    table.
    """

    approach: str
    orientation: float
    height: float
    gx: float
    depth: float = 0.0
    tilt: float = 0.0
    gy: float = 0.0

    def X_OP(self) -> RigidTransform:
        if self.approach == "top":
            R = RotationMatrix.MakeZRotation(self.orientation).multiply(
                RotationMatrix.MakeXRotation(math.pi)).multiply(
                RotationMatrix.MakeYRotation(self.tilt))
            return RigidTransform(R, np.array([0.0, 0.0, self.height])
                                  - R.multiply([self.gx, self.gy, 0.0]))
        sign = 1.0 if self.orientation == 0.0 else -1.0
        x_axis, y_axis = np.array([0, sign, 0.0]), np.array([0, 0, sign])
        R = RotationMatrix(np.column_stack([x_axis, y_axis, np.cross(x_axis, y_axis)]))
        return RigidTransform(R, np.array([0.0, 0.0, self.height])
                              - R.multiply([self.gx, 0.0, self.depth]))


TILTS = (0.0, math.radians(-20.0), math.radians(20.0))
"""Tilts of a top palm about y_P, rad: negative lowers the thumb side towards the table."""
GY_OFFSETS = (0.0, 0.02)
"""Offsets of a top palm's object axis along y_P, m: +0.02 centres it between the thumb base
(y_P = 44 mm) and the middle finger (10 mm), for objects narrower than the finger spread."""
GX_STEP = 0.015
DEPTH_STEP = 0.025
HEIGHT_STEP = 0.03
"""Grid steps of the coarse candidate search, m; the best candidates are refined at half steps."""


def _coarse_palms(obj: objects.ObjectModel) -> list[_Palm]:
    """The coarse grid of palm placements for ``obj``."""
    palms = []
    if obj.rotating:
        yaws = (0.0,)
    else:
        yaws = tuple(np.arange(4) * obj.symmetry_period / 4)
    for yaw in yaws:
        for tilt in TILTS:
            for above in np.arange(0.07, 0.2201, HEIGHT_STEP):
                for gx in np.arange(0.0, 0.0801, GX_STEP):
                    for gy in GY_OFFSETS:
                        palms.append(_Palm("top", float(yaw), float(obj.height + above),
                                           float(gx), tilt=tilt, gy=gy))
    for flip in (0.0, 1.0):
        for fraction in (0.5, 0.7):
            height = fraction * obj.height
            if height < 0.065:  # the palm must stay above the table
                continue
            for depth in np.arange(0.10, 0.2001, DEPTH_STEP):
                for gx in np.arange(0.0, 0.0801, GX_STEP):
                    palms.append(_Palm("side", flip, float(height), float(gx), float(depth)))
    return palms


def _neighbours(palm: _Palm) -> list[_Palm]:
    """Placements around ``palm`` at half the coarse steps."""
    out = []
    for dg in (-GX_STEP / 2, 0.0, GX_STEP / 2):
        if palm.approach == "top":
            for dh in (-HEIGHT_STEP / 2, 0.0, HEIGHT_STEP / 2):
                out.append(_Palm("top", palm.orientation, palm.height + dh, palm.gx + dg,
                                 tilt=palm.tilt, gy=palm.gy))
        else:
            for dd in (-DEPTH_STEP / 2, 0.0, DEPTH_STEP / 2):
                out.append(_Palm("side", palm.orientation, palm.height, palm.gx + dg,
                                 palm.depth + dd))
    return [p for p in out if p != palm]


def _box_points(centre, size, n: int = 5) -> np.ndarray:
    """Points on the surface of a box (P frame), a grid of ``n`` per edge on each face."""
    grid = np.linspace(-0.5, 0.5, n)
    points = []
    for axis in range(3):
        a, b = [i for i in range(3) if i != axis]
        for side in (-0.5, 0.5):
            for u in grid:
                for v in grid:
                    p = np.zeros(3)
                    p[axis], p[a], p[b] = side, u, v
                    points.append(p)
    return np.asarray(centre) + np.asarray(points) * np.asarray(size)


_PALM_POINTS = np.vstack([_box_points(*hand.PALM_BOX), _box_points(*hand.THUMB_MOUNT_BOX)])


def _clear(obj: objects.ObjectModel, points_O: np.ndarray, radius: float) -> np.ndarray:
    """Whether spheres of ``radius`` at ``points_O`` keep CLEARANCE from the object and table."""
    return ((obj.signed_distance(points_O) > radius + CLEARANCE)
            & (points_O[:, 2] > radius + CLEARANCE))


def _palm_clear(obj: objects.ObjectModel, X_OP: RigidTransform) -> bool:
    points = X_OP.multiply(_PALM_POINTS.T).T
    if not np.all(_clear(obj, points, 0.0)):
        return False
    # No part of the object inside the palm blocks (the grid cannot see a small object).
    X_PO = X_OP.inverse()
    probe = X_PO.multiply(obj.closest_surface_point(X_OP.translation())[0]).reshape(3)
    for centre, size in (hand.PALM_BOX, hand.THUMB_MOUNT_BOX):
        if np.all(np.abs(probe - np.asarray(centre)) <= np.asarray(size) / 2):
            return False
    return True


def _segment_points(a: np.ndarray, b: np.ndarray, n: int) -> np.ndarray:
    """``n`` points from ``a`` to ``b`` along the last axis pair (..., 3) -> (..., n, 3)."""
    t = np.linspace(0.0, 1.0, n)[:, None]
    return a[..., None, :] * (1 - t) + b[..., None, :] * t


PAD_SAMPLES = 7
"""Probe points along the distal axis, joint to tip centre: the fingertip capsule's spine."""


def _close_finger(obj, X_OB: RigidTransform, start: np.ndarray, end: np.ndarray):
    """Close one finger on ``obj`` from the posture ``start`` to ``end`` (rad).

    Returns the joint angles of the fingertip capsule's first touch that follows a clear stretch
    of the path (where the pre-shaped finger starts) and the spine point of the capsule nearest
    the object then (O, m); None when no such touch exists (the finger misses, or a link or the
    table is always met first).
    """
    def path(t):
        return start + np.atleast_1d(t)[:, None] * (end - start)

    def geometry(t):
        joints = FINGER.joint_points(path(t)) @ X_OB.rotation().matrix().T + X_OB.translation()
        links = np.concatenate([_segment_points(joints[:, 0], joints[:, 1], 5),
                                _segment_points(joints[:, 1], joints[:, 2], 3)], axis=1)
        spine = _segment_points(joints[:, 2], joints[:, 3], PAD_SAMPLES)
        return links, spine

    def spine_gaps(spine):
        n = len(spine)
        return obj.signed_distance(spine.reshape(-1, 3)).reshape(n, -1) - hand.FINGERTIP_RADIUS

    s = np.linspace(0.0, 1.0, CLOSING_SAMPLES)
    links, spine = geometry(s)
    n_links = links.shape[1]
    # One distance query for every probe point: link axes and the fingertip spine.
    gaps = obj.signed_distance(np.concatenate([links, spine], axis=1).reshape(-1, 3))
    gaps = gaps.reshape(len(s), -1)
    link_gap = gaps[:, :n_links].min(axis=1) - hand.LINK_RADIUS
    tip_gap = gaps[:, n_links:].min(axis=1) - hand.FINGERTIP_RADIUS
    table_gap = np.minimum(links[..., 2].min(axis=1) - hand.LINK_RADIUS,
                           spine[..., 2].min(axis=1) - hand.FINGERTIP_RADIUS)
    # The contact: the first sample where the tip touches, with the links and the table clear
    # there and on the WINDOW samples before it (where the finger starts, pre-shaped).
    clear = (tip_gap > 0.0) & (link_gap > 0.0) & (table_gap > CLEARANCE)
    touch = (tip_gap <= 0.0) & (link_gap > 0.0) & (table_gap > CLEARANCE)
    window = np.convolve(clear, np.ones(WINDOW), mode="full")[:len(s)]  # clear in [j-W+1, j]
    ready = np.concatenate([[False], window[:-1] >= WINDOW])  # W clear samples before j
    candidates = np.flatnonzero(touch & ready)
    if len(candidates) == 0:
        return None
    k = candidates[0]
    # Refine the touch inside [s[k-1], s[k]]: three vectorised passes of REFINE samples each
    # narrow it to about 1e-5 of a sample step (a few nanometres at the fingertip).
    lo, hi = s[k - 1], s[k]
    for _ in range(3):
        t = np.linspace(lo, hi, REFINE)
        first = np.flatnonzero(spine_gaps(geometry(t)[1]).min(axis=1) <= 0.0)[0]
        lo, hi = t[first - 1], t[first]
    t = hi
    spine = geometry(t)[1][0]
    return path(t)[0], spine[np.argmin(spine_gaps(spine[None])[0])]


EDGE_MARGIN = 0.003
"""A planned contact keeps this distance (m) from the edges of its face, so that a small pose
error or slip does not put the fingertip on an edge, where the normal is undefined."""


def inside_a_face(obj, E: np.ndarray, n: np.ndarray) -> bool:
    """Whether the surface around ``E`` within EDGE_MARGIN is one face with normal ``n``."""
    hit = obj.ray_intersection(E + 0.01 * n, -n)
    if hit is None or np.dot(hit.normal, n) < 1.0 - 1e-9:
        return False  # E lies on an edge: its face normal is not the contact direction
    t1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(n, t1)
    for t in (t1, -t1, t2, -t2):
        probe = obj.ray_intersection(E + EDGE_MARGIN * t + 0.01 * n, -n)
        if probe is None or probe.face != hit.face:
            return False
    return True


def _finger_plan(obj, finger: str, X_OP: RigidTransform) -> FingerPlan | None:
    """The plan of one finger for the palm at ``X_OP``: the first closing path whose touch lies
    inside a face and leaves room for a clear, reachable approach line; None if none does."""
    X_OB = X_OP.multiply(hand.FINGER_BASES[finger])
    X_BO = X_OB.inverse()
    # Abduct so that the finger's flexion plane passes through the centre of mass, if it can.
    c_B = X_BO.multiply(obj.p_OCm)
    lower, upper = hand.ABDUCTION_LIMITS
    aim = float(np.clip(math.atan2(-c_B[1], c_B[2]), lower + ABDUCTION_MARGIN,
                        upper - ABDUCTION_MARGIN))
    for start, end in CLOSINGS:
        touch = _close_finger(obj, X_OB, start + [aim, 0, 0], end + [aim, 0, 0])
        if touch is None:
            continue
        q_touch, spine_point = touch
        E, n = obj.closest_surface_point(spine_point)
        E, n = np.asarray(E).reshape(3), np.asarray(n).reshape(3)
        if not inside_a_face(obj, E, n):
            continue
        tip = X_OB.multiply(FINGER.forward(q_touch))
        for distance in APPROACH_DISTANCES:
            start_tip = tip + distance * n
            if (_clear(obj, (spine_point + distance * n)[None], hand.FINGERTIP_RADIUS)[0]
                    and FINGER.is_reachable(X_BO.multiply(start_tip))
                    and FINGER.is_reachable(X_BO.multiply(tip + 0.5 * distance * n))):
                return FingerPlan(finger, E, -n, E + distance * n, q_touch, tip)
    return None


def _candidate(obj, approach: str, X_OP: RigidTransform) -> GraspPlan | None:
    if not _palm_clear(obj, X_OP):
        return None
    thumb = _finger_plan(obj, "thumb", X_OP)
    if thumb is None:  # the thumb opposes the fingers: no grasp without it
        return None
    plans = [thumb] + [p for f in hand.FINGERS[1:] if (p := _finger_plan(obj, f, X_OP)) is not None]
    if len(plans) < MIN_FINGERS:
        return None
    dq = grasp_quality(obj, [p.E for p in plans], [p.d for p in plans])
    return GraspPlan(obj.name, approach, X_OP, tuple(plans), dq)


REFINED = 3
"""How many of the best coarse candidates are refined."""


def plan_grasp(obj: objects.ObjectModel, *,
               palm_reachable: Callable[[RigidTransform], bool] | None = None) -> GraspPlan:
    """The planned grasp of ``obj`` (see the module docstring). Deterministic.

    Candidates are taken in order of Q-distance; the first whose grasp forces hold the object
    within the fingertip limit, and whose palm pose ``X_OP`` passes ``palm_reachable`` when given
    (e.g. the arm's inverse kinematics at the object's nominal pose in a scene), is the plan.
    Raises ``ValueError`` when there is none.
    """
    scored = [(c.dq, i, c, palm) for i, palm in enumerate(_coarse_palms(obj))
              if (c := _candidate(obj, palm.approach, palm.X_OP())) is not None]
    scored.sort(key=lambda item: (item[0], item[1]))
    candidates = [item[2] for item in scored]
    for _, _, _, palm in scored[:REFINED]:
        candidates += [c for p in _neighbours(palm)
                       if (c := _candidate(obj, p.approach, p.X_OP())) is not None]
    candidates.sort(key=lambda c: c.dq)
    for best in (c for c in candidates if c.dq < 0.0):
        try:
            forces = grasp_forces([f.E for f in best.fingers], [f.d for f in best.fingers],
                                  obj.friction_fingertip, mass=obj.mass, center=obj.p_OCm)
        except GraspForceError:
            continue  # force closure, but too weak to hold the object within the 10 N limit
        if palm_reachable is not None and not palm_reachable(best.X_OP):
            continue
        fingers = tuple(FingerPlan(f.finger, f.E, f.d, f.I, f.q_contact, f.tip_at_contact,
                                   float(force))
                        for f, force in zip(best.fingers, forces.normal_forces))
        return GraspPlan(best.object_name, best.approach, best.X_OP, fingers, best.dq)
    raise ValueError(f"object {obj.name}: no candidate palm pose gives a force-closure grasp "
                     "that holds it within the fingertip force limit"
                     + (" and that the arm reaches" if palm_reachable is not None else ""))


PLANS_FILE = "planned_grasps.yaml"
"""The catalog's planned grasps, shipped in ``diagrams/``: ``adagrasp plans`` writes it."""
PLANS_COMMAND = f"adagrasp plans --out diagrams/{PLANS_FILE}"


@lru_cache(maxsize=None)
def planned_grasp(name: str) -> GraspPlan:
    """The planned grasp of the object called ``name``: the shipped one
    (``diagrams/planned_grasps.yaml``) for a catalog object, else :func:`plan_grasp`, computed
    once per process. Planning a catalog object takes 1-15 s; reading its plan, nothing."""
    shipped = shipped_plans().get(name)
    return shipped if shipped is not None else plan_grasp(objects.get(name))


def plan_to_data(plan: GraspPlan) -> dict:
    """``plan`` as plain data (floats kept exactly: YAML and JSON write their shortest repr)."""
    def floats(array) -> list[float]:
        return [float(v) for v in np.ravel(array)]

    return {"object": plan.object_name, "approach": plan.approach,
            "X_OP": [floats(row) for row in plan.X_OP.GetAsMatrix4()[:3]],
            "dq": float(plan.dq),
            "fingers": [{"finger": f.finger, "E": floats(f.E), "d": floats(f.d), "I": floats(f.I),
                         "q_contact": floats(f.q_contact),
                         "tip_at_contact": floats(f.tip_at_contact), "force": float(f.force)}
                        for f in plan.fingers]}


def plan_from_data(data: dict) -> GraspPlan:
    """The :class:`GraspPlan` that :func:`plan_to_data` wrote. Raises ValueError naming the
    object and the field for malformed data."""
    name = data.get("object", "?") if isinstance(data, dict) else "?"
    try:
        X_OP = RigidTransform(np.vstack([np.array(data["X_OP"], dtype=float), [0, 0, 0, 1]]))
        fingers = tuple(
            FingerPlan(str(f["finger"]), *(np.array(f[k], dtype=float).reshape(3) for k in
                                           ("E", "d", "I", "q_contact", "tip_at_contact")),
                       float(f["force"]))
            for f in data["fingers"])
        return GraspPlan(str(data["object"]), str(data["approach"]), X_OP, fingers,
                         float(data["dq"]))
    except (KeyError, TypeError, ValueError, RuntimeError) as error:
        raise ValueError(f"planned grasp of {name!r}: malformed ({type(error).__name__}: "
                         f"{error})") from None


PLAN_TOLERANCE = 1e-9
"""How far a plan computed again may move from the shipped one, in every number (m, rad, N):
another CPU's rounding moves it by far less; a change to the planner, by far more."""


def plan_difference(a: GraspPlan, b: GraspPlan, atol: float = PLAN_TOLERANCE) -> str | None:
    """None if plans ``a`` and ``b`` have the same object, approach and fingers and every number
    within ``atol`` (m, rad, N); else the first field that differs, e.g. ``"index E differs by
    2.1e-05 (tolerance 1e-09)"``."""
    data_a, data_b = plan_to_data(a), plan_to_data(b)
    names_a, names_b = ([f["finger"] for f in d["fingers"]] for d in (data_a, data_b))
    for label, x, y in (("object", data_a["object"], data_b["object"]),
                        ("approach", data_a["approach"], data_b["approach"]),
                        ("fingers", names_a, names_b)):
        if x != y:
            return f"{label} {x!r} != {y!r}"
    numbers = [("X_OP", data_a["X_OP"], data_b["X_OP"]), ("dq", data_a["dq"], data_b["dq"])]
    numbers += [(f"{fa['finger']} {key}", fa[key], fb[key])
                for fa, fb in zip(data_a["fingers"], data_b["fingers"])
                for key in ("E", "d", "I", "q_contact", "tip_at_contact", "force")]
    for label, x, y in numbers:
        gap = float(np.max(np.abs(np.subtract(x, y))))
        if not gap <= atol:  # NaN differs too
            return f"{label} differs by {gap:.2g} (tolerance {atol:g})"
    return None


def plans_yaml(plans: list[GraspPlan], command: str = PLANS_COMMAND) -> str:
    """The text of a plans file: a header saying how it was made, then one entry per object."""
    header = (f"# Planned grasps of the catalog objects, generated by\n#   {command}\n"
              "# (adagrasp_drake.grasp.planning.plan_grasp at zero pose error: the best plan\n"
              "# whose palm pose the arm reaches at the default scenario's placement, see\n"
              "# adagrasp_drake.sim.diagram.default_reachability; read by planned_grasp).\n"
              "# Object frame O, metres, radians, newtons. Do not edit by hand.\n")
    body = yaml.safe_dump({"plans": [plan_to_data(p) for p in plans]}, sort_keys=False,
                          default_flow_style=None, width=100)
    return header + body


@lru_cache(maxsize=None)
def shipped_plans() -> dict[str, GraspPlan]:
    """The plans in ``diagrams/planned_grasps.yaml`` by object name ({} if the file is missing).
    Raises ValueError naming the file for a malformed one."""
    from adagrasp_drake.paths import diagrams_dir

    return load_plans(diagrams_dir() / PLANS_FILE)


def load_plans(path) -> dict[str, GraspPlan]:
    """The plans in the YAML file ``path`` by object name ({} if there is no such file)."""
    path = Path(path)
    if not path.is_file():
        return {}
    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    try:
        entries = (yaml.load(path.read_text(encoding="utf-8"), Loader=loader) or {})["plans"]
        return {plan.object_name: plan for plan in map(plan_from_data, entries)}
    except (KeyError, TypeError, ValueError, yaml.YAMLError) as error:
        raise ValueError(f"plans file {str(path)!r}: {' '.join(str(error).split())}; "
                         f"regenerate it with {PLANS_COMMAND}") from None
