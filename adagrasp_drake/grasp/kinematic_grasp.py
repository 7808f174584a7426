"""Kinematic grasp simulation: where planned fingers touch an object that is not where expected.

This is the kinematic grasp behind the grasp-quality maps (:mod:`adagrasp_drake.grasp.maps`),
built to predict what the force-coordination grasp in the simulator does. The hand stands at
the planned palm pose ``plan.X_OP`` in the *nominal* object frame N; the object stands at its
true pose ``X_NO = error.transform()`` on the table (``z = 0`` in N). The model follows the
controller: the palm comes straight down from :data:`~adagrasp_drake.robot.approach.APPROACH_HEIGHT`
above its pose with the hand open; then every planned finger sweeps the path the finger
controller gives it (:mod:`adagrasp_drake.grasp.finger_sweep`: from the open hand by a linear
joint motion to the start of its approach line ``I_i``, along the line through ``E_i`` and on by
the overtravel) until its fingertip capsule meets the true object. There it stops (a touch
holds the finger in the pre-grasp); the contact is the object's surface point nearest the
fingertip's spine, with the normal there. A finger whose path ends (the overtravel, the
workspace edge, the table) without a touch *misses*. No dynamics: a touching finger does not
push the object, and the grasp forces are not modelled.

With an ``estimate`` of the error (finger compensation) every line is first moved with the
estimated object, ``E' = T(ê) E``, ``d' = R(ê) d``, ``I' = T(ê) I``; the fingers sweep from the
open hand again, with the shorter overtravel of a pre-grasp aimed by an estimate. A replanned
line whose tip target or start lies outside the workspace is replaced by one to the nearest
surface point of the estimated object whose tip centre ``p + r n`` and start ``p + (r + s) n``
are both reachable (``r`` the fingertip radius, ``s`` the finger's planned approach distance,
``n`` the outward normal): a local search described in
:meth:`GraspSimulator.nearest_reachable_line`. A finger for which the search finds no such point
is *dropped*: it stays open and the grasp goes on with the others.

Regions: "out" when the hand interferes with the object (the palm or thumb-mount box, sampled on
its surfaces at :data:`PALM_SAMPLE_SPACING`, or an open finger meets it during the descent; a
finger's proximal or middle link meets it before that finger's fingertip does: links have no
touch sensing and would push it) or fewer than two fingers touch; else "fc" when the contacts
made are in force closure (Q-distance < 0) *and* hold the object's weight with normal forces no
larger than the fingers' commanded grasp forces (:func:`~adagrasp_drake.grasp.forces.weight_held`:
four fingers wrapping a sphere from one side are in force closure, but only with forces the
force-coordination grasp never commands; it drops such spheres); else "grasp". All lengths in
m, angles in rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adagrasp_drake.grasp import finger_sweep
from adagrasp_drake.grasp.forces import commanded_grasp_force, weight_held
from adagrasp_drake.robot import hand
from adagrasp_drake.robot.approach import APPROACH_HEIGHT, FingerApproach
from adagrasp_drake.robot.finger_kinematics import reachable_many
from adagrasp_drake.objects import ObjectModel
from adagrasp_drake.grasp.planning import GraspPlan, grasp_quality
from adagrasp_drake.objects.pose import PoseError

MISS_REASONS = ("no hit", "out of reach", "table", "link")
"""Why a finger makes no contact: its path ends without a touch; the workspace edge stops it
first; the table does; a link other than the fingertip meets the object first (region "out")."""

REGIONS = ("out", "grasp", "fc")
"""The regions of a grasp: interference or fewer than two fingers touching ("out"); contacts
without force closure ("grasp"); contacts with ``dq < 0`` ("fc")."""

OVERTRAVEL = FingerApproach.overtravel
"""The fingers' travel past the expected contact before they count as missed, m: the
controller's (``FingerApproach.overtravel``); a compensated grasp uses
``FingerApproach.refined_overtravel``, as the controller does after an estimate."""
REFINED_OVERTRAVEL = FingerApproach.refined_overtravel
DESCENT_STEP = 0.005
"""Spacing of the open hand's checked heights in its descent onto the planned pose, m."""

PALM_SAMPLE_SPACING = 0.004
"""Largest spacing of the samples on the palm and thumb-mount box surfaces, m. A Φ40 mm sphere
can poke at most 0.2 mm between samples."""

SEARCH_RADIUS = 0.030
"""How far from the replanned target the nearest-reachable-point search looks, m."""
SEARCH_RING_STEP = 0.002
SEARCH_ANGLES = 24
"""Probe rings of the search: radii every SEARCH_RING_STEP up to SEARCH_RADIUS, this many angles."""
REFINE_SAMPLES = 20
"""Samples on the segment from the target to the first reachable probe, to refine the point."""
SCREEN_CHUNK = 48
SCREEN_GROWTH = 4
"""Probes tested in the first chunk of the search, and the growth factor of the next chunks."""


@dataclass(frozen=True, eq=False)
class Contact:
    """A finger's contact on the object: ``point`` and *inward* unit ``normal`` in the true object
    frame O (m), and the finger's tip centre ``tip_N`` then, in the nominal object frame N (m)."""

    finger: str
    point: np.ndarray
    normal: np.ndarray
    tip_N: np.ndarray


@dataclass(frozen=True, eq=False)
class KinematicGrasp:
    """The outcome of one kinematic grasp.

    ``contacts`` has one entry per planned finger (``fingers``), None where the finger has no
    contact: it ``missed`` (with the reason in ``miss_reasons``, :data:`MISS_REASONS`), or
    compensation found no reachable target for it and left it out of the grasp (``dropped``).
    Either way the grasp goes on with the fingers that touched.
    ``dq`` is the Q-distance of the contacts made (true object frame, the object's fingertip
    friction, centre of mass and torque scale 1/ρ); ``math.inf`` when fewer than two fingers made
    contact (no grasp to rate). ``region`` is one of :data:`REGIONS`. ``replanned`` names the
    fingers whose compensated target left the workspace and was moved to the nearest reachable
    surface point (or dropped).
    """

    object_name: str
    error: PoseError
    estimate: PoseError | None
    fingers: tuple[str, ...]
    contacts: tuple[Contact | None, ...]
    dq: float
    region: str
    missed: tuple[str, ...]
    miss_reasons: tuple[str, ...]
    dropped: tuple[str, ...] = ()
    replanned: tuple[str, ...] = ()

    @property
    def points(self) -> np.ndarray:
        """The contact points made, (N, 3) in the true object frame, m."""
        return np.array([c.point for c in self.contacts if c is not None]).reshape(-1, 3)

    @property
    def normals(self) -> np.ndarray:
        """The inward unit normals of the contacts made, (N, 3) in the true object frame."""
        return np.array([c.normal for c in self.contacts if c is not None]).reshape(-1, 3)

    @property
    def force_closure(self) -> bool:
        return self.region == "fc"


@dataclass(frozen=True, eq=False)
class ApproachLine:
    """A finger's approach line in the nominal object frame N (m): the contact point's start
    ``I``, inward unit direction ``d``, expected contact ``E = I + s d`` and the finger's tip
    centre ``tip`` when its contact point is at ``E``."""

    I: np.ndarray
    d: np.ndarray
    E: np.ndarray
    tip: np.ndarray
    s: float


def _box_surface_samples(centre, size, spacing: float) -> np.ndarray:
    """Points on the six faces of a box (centre, size in its frame), at most ``spacing`` apart."""
    centre, size = np.asarray(centre, float), np.asarray(size, float)
    counts = [max(2, int(math.ceil(extent / spacing)) + 1) for extent in size]
    grids = [np.linspace(-0.5, 0.5, n) for n in counts]
    faces = []
    for axis in range(3):
        a, b = [i for i in range(3) if i != axis]
        u, v = np.meshgrid(grids[a], grids[b], indexing="ij")
        for side in (-0.5, 0.5):
            face = np.zeros((u.size, 3))
            face[:, axis], face[:, a], face[:, b] = side, u.ravel(), v.ravel()
            faces.append(face)
    return centre + np.vstack(faces) * size


def _rz(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _pose(error: PoseError) -> tuple[np.ndarray, np.ndarray]:
    """Rotation and translation of ``error.transform()`` as numpy arrays."""
    return _rz(error.dtheta), np.array([error.dx, error.dy, 0.0])


def _checked(name: str, error) -> PoseError:
    """``error`` if it is a PoseError with finite fields, else a ValueError naming ``name``."""
    if not isinstance(error, PoseError):
        raise ValueError(f"{name} must be a PoseError, got {error!r}")
    for field in ("dx", "dy", "dtheta"):
        if not math.isfinite(getattr(error, field)):
            raise ValueError(f"{name}.{field} must be finite, got {getattr(error, field)!r}")
    return error


def _tangent_basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = np.cross(n, helper)
    t1 /= np.linalg.norm(t1)
    return t1, np.cross(n, t1)




class GraspSimulator:
    """The kinematic grasp of one plan on one object, prepared for many pose errors.

    Precomputes the palm samples in N, the finger base frames, the nominal approach lines, the
    open hand's descent and the planned lines' sweeps, so a grasp-quality map pays for them once.
    ``overtravel`` and ``refined_overtravel`` (m, >= 0) are the travel past ``E_i`` before a
    finger counts as missed in a direct and in a compensated grasp; ``descent`` (m, >= 0) how far
    the open hand comes down onto the planned pose. Raises ``ValueError`` if the plan is for
    another object or a length is negative or NaN.
    """

    def __init__(self, obj: ObjectModel, plan: GraspPlan, *, overtravel: float = OVERTRAVEL,
                 refined_overtravel: float = REFINED_OVERTRAVEL,
                 descent: float = APPROACH_HEIGHT):
        if plan.object_name != obj.name:
            raise ValueError(f"plan is for {plan.object_name!r}, not for the object {obj.name!r}")
        for name, value in (("overtravel", overtravel), ("refined_overtravel", refined_overtravel),
                            ("descent", descent)):
            if (isinstance(value, bool) or not isinstance(value, (int, float))
                    or not math.isfinite(value) or value < 0.0):
                raise ValueError(f"{name} must be a finite number >= 0 m, got {value!r}")
        self.obj = obj
        self.plan = plan
        self.overtravel = float(overtravel)
        self.refined_overtravel = float(refined_overtravel)
        self.radius = hand.FINGERTIP_RADIUS
        self.fingers = plan.finger_names
        X_NP = plan.X_OP
        self._R_NP = X_NP.rotation().matrix()
        self._p_NP = X_NP.translation()
        samples_P = np.vstack([_box_surface_samples(c, s, PALM_SAMPLE_SPACING)
                               for c, s in (hand.PALM_BOX, hand.THUMB_MOUNT_BOX)])
        self._palm_N = samples_P @ self._R_NP.T + self._p_NP
        self._boxes = tuple((np.asarray(c, float), np.asarray(s, float) / 2)
                            for c, s in (hand.PALM_BOX, hand.THUMB_MOUNT_BOX))
        self._X_BN = []
        for finger in self.fingers:
            X_BN = X_NP.multiply(hand.FINGER_BASES[finger]).inverse()
            self._X_BN.append((X_BN.rotation().matrix(), X_BN.translation()))
        self._R_BN = np.array([R for R, _ in self._X_BN]).reshape(-1, 3, 3)
        self._p_BN = np.array([p for _, p in self._X_BN]).reshape(-1, 3)
        self._lines = tuple(
            ApproachLine(np.asarray(f.I, float), np.asarray(f.d, float), np.asarray(f.E, float),
                  np.asarray(f.tip_at_contact, float), float(np.linalg.norm(f.E - f.I)))
            for f in plan.fingers)
        self._centre_O = np.asarray(obj.p_OCm, float)
        self._bound = float(obj.max_distance_from_com)
        self._s = np.array([line.s for line in self._lines])
        self._E = np.array([line.E for line in self._lines]).reshape(-1, 3)
        self._probe_cache: tuple[np.ndarray, np.ndarray] | None = None
        heights = np.arange(0.0, float(descent) + 1e-9, DESCENT_STEP)
        fingers_N = np.vstack([np.zeros((0, 3))] + [(finger_sweep.open_hand_points() - p) @ R
                                                    for R, p in self._X_BN])
        open_hand = np.vstack([self._palm_N, fingers_N])
        radii = np.concatenate([np.zeros(len(self._palm_N)),
                                np.tile(finger_sweep.RADII, len(self._X_BN))])
        self._descent = (np.vstack([open_hand + [0.0, 0.0, h] for h in heights]),
                         np.tile(radii, len(heights)))
        self._start = (open_hand + [0.0, 0.0, float(descent)], radii)
        self._planned_sweeps = self._sweeps(self._lines, self.overtravel)
        self._grasp_forces = [commanded_grasp_force(f.force, FingerApproach.grasp_force_scale,
                                                    FingerApproach.min_grasp_force)
                              for f in plan.fingers]

    @property
    def lines(self) -> tuple[ApproachLine, ...]:
        """The planned approach lines of the plan's fingers, in plan order (N frame)."""
        return self._lines

    # --- reachability and lines ------------------------------------------------------------

    def _reachable_each(self, tips_N: list[np.ndarray]) -> np.ndarray:
        """Whether finger ``k`` can reach ``tips_N[k]`` ((M, 3), N frame), for every finger at
        once: (n_fingers, M) booleans, from one vectorised test."""
        if not tips_N:
            return np.zeros((0, 1), dtype=bool)
        stacked = np.concatenate([np.asarray(t, float).reshape(-1, 3) @ R.T + p
                                  for t, (R, p) in zip(tips_N, self._X_BN)])
        return reachable_many(stacked).reshape(len(tips_N), -1)

    def _probes(self) -> tuple[np.ndarray, np.ndarray]:
        """Surface points and outward normals (object frame) of every finger's search probes,
        (n_fingers, P, 3) each, nearest the finger's target first; computed once."""
        if self._probe_cache is None:
            radii = np.arange(SEARCH_RING_STEP, SEARCH_RADIUS + 1e-12, SEARCH_RING_STEP)
            angles = 2.0 * np.pi * np.arange(SEARCH_ANGLES) / SEARCH_ANGLES
            rho = np.repeat(radii, SEARCH_ANGLES)[:, None]
            phi = np.tile(angles, len(radii))[:, None]
            points, normals = [], []
            for line in self._lines:
                n = -line.d
                t1, t2 = _tangent_basis(n)
                tangent = line.E + rho * (np.cos(phi) * t1 + np.sin(phi) * t2)
                p, o = self.obj.closest_surface_point(np.vstack([tangent, tangent - 0.5 * rho * n]))
                order = np.argsort(np.linalg.norm(p - line.E, axis=1), kind="stable")
                points.append(p[order])
                normals.append(o[order])
            self._probe_cache = (np.stack(points), np.stack(normals))
        return self._probe_cache

    def nearest_reachable_line(self, k: int, estimate: PoseError) -> ApproachLine | None:
        """The approach line of finger ``k`` to the nearest reachable surface point of the object
        at the estimated pose, near its replanned target ``T(ê) E_k``; None if none is found.

        A local search in the object frame: probe points on rings about ``E_k`` (radii every
        :data:`SEARCH_RING_STEP` up to :data:`SEARCH_RADIUS`, :data:`SEARCH_ANGLES` angles) in
        ``E_k``'s tangent plane, and the same pushed inwards by half the ring radius (so that they
        fall onto neighbouring faces too), projected onto the surface with
        :meth:`ObjectModel.closest_surface_point` (once: they do not depend on the estimate). A
        surface point ``p`` (outward normal ``n``) qualifies when its tip centre ``p + r n`` and
        start ``p + (r + s) n``, carried to the estimated pose, are reachable. The nearest
        qualifying probe is then refined on the projected segment from ``E_k`` to it
        (:data:`REFINE_SAMPLES` samples). The new line approaches along ``-n`` with the finger's
        planned approach distance ``s``, touching with the rounded tip.
        """
        return self._nearest_reachable_lines(np.array([k]), estimate).get(k)

    def _nearest_reachable_lines(self, ks: np.ndarray,
                                 estimate: PoseError) -> dict[int, ApproachLine]:
        """:meth:`nearest_reachable_line` of the fingers ``ks`` together (one vectorised
        reachability test per stage for all of them); fingers without an answer are left out."""
        R_NE, p_NE = _pose(estimate)
        points, normals = self._probes()
        found = self._first_reachable(ks, points[ks], normals[ks], R_NE, p_NE)
        if not found:
            return {}
        ks = np.array(sorted(found))
        far = np.stack([found[k][0] for k in ks])
        lam = np.linspace(0.0, 1.0, REFINE_SAMPLES + 1)[1:, None, None]
        segments = (self._E[ks] + lam * (far - self._E[ks])).transpose(1, 0, 2)
        p, o = self.obj.closest_surface_point(segments.reshape(-1, 3))
        refined = self._first_reachable(ks, p.reshape(segments.shape), o.reshape(segments.shape),
                                        R_NE, p_NE)
        return {int(k): (refined.get(k) or found[k])[1] for k in ks}

    def _first_reachable(self, ks: np.ndarray, points: np.ndarray, outward: np.ndarray,
                         R_NE: np.ndarray, p_NE: np.ndarray
                         ) -> dict[int, tuple[np.ndarray, ApproachLine]]:
        """For each finger ``ks[j]``, the first of ``points[j]`` ((len(ks), P, 3), object frame,
        with ``outward`` normals, nearest the target first) whose line at the estimated pose
        (R_NE, p_NE) is reachable: ``{k: (point, line in N)}``, fingers without one left out.
        Tested in growing chunks, nearest first, all fingers together: the tip centres in one
        vectorised test per chunk, then the starts of the tips that passed."""
        found: dict[int, tuple[np.ndarray, ApproachLine]] = {}
        pending = np.arange(len(ks))
        begin, size = 0, SCREEN_CHUNK
        while len(pending) and begin < points.shape[1]:
            p = points[pending, begin:begin + size]
            n_N = outward[pending, begin:begin + size] @ R_NE.T
            E_N = p @ R_NE.T + p_NE
            tips_N = E_N + self.radius * n_N
            R_BN, p_BN = self._R_BN[ks[pending]], self._p_BN[ks[pending]]
            tips_B = np.einsum("fij,fmj->fmi", R_BN, tips_N) + p_BN[:, None, :]
            ok = reachable_many(tips_B.reshape(-1, 3)).reshape(tips_B.shape[:2])
            f, m = np.nonzero(ok)
            starts_B = tips_B[f, m] + self._s[ks[pending]][f, None] * np.einsum(
                "fij,fj->fi", R_BN[f], n_N[f, m])
            ok[f, m] = reachable_many(starts_B)
            hit = ok.any(axis=1)
            first = ok.argmax(axis=1)
            for j in np.flatnonzero(hit):
                k, i, s = int(ks[pending[j]]), first[j], self._s[ks[pending[j]]]
                found[k] = (p[j, i], ApproachLine(E_N[j, i] + s * n_N[j, i], -n_N[j, i], E_N[j, i],
                                           tips_N[j, i], s))
            pending = pending[~hit]
            begin, size = begin + size, SCREEN_GROWTH * size
        return found

    def compensated_lines(self, estimate: PoseError
                          ) -> tuple[list[ApproachLine | None], tuple[str, ...]]:
        """The approach lines replanned for ``estimate`` (N frame; None where no reachable point
        was found) and the names of the fingers whose target had to move to a reachable point."""
        R, t = _pose(estimate)
        moved = [ApproachLine(R @ line.I + t, R @ line.d, R @ line.E + t, R @ line.tip + t, line.s)
                 for line in self._lines]
        ok = self._reachable_each([(m.tip, m.tip + (m.I - m.E)) for m in moved]).all(axis=1)
        replan = np.flatnonzero(~ok)
        nearest = self._nearest_reachable_lines(replan, estimate) if len(replan) else {}
        lines = [nearest.get(k) if not ok[k] else line for k, line in enumerate(moved)]
        return lines, tuple(self.fingers[k] for k in replan)

    # --- the sweeps ---------------------------------------------------------------------------

    def _sweeps(self, lines: list[ApproachLine | None], overtravel: float) -> list:
        """Per line (None stays None): the finger's sampled path from the open hand
        (:func:`finger_sweep.sweep`), cut where a capsule would enter the table, as
        ``(capsule spine points (T, S, 3) in N, fingertip centres (T, 3) in N, end reason)``;
        the reason is the one a finger that touches nothing there misses with."""
        out = []
        for k, line in enumerate(lines):
            if line is None:
                out.append(None)
                continue
            R, p = self._X_BN[k]
            start_B = R @ (line.tip - line.s * line.d) + p  # as the controller rebuilds it
            path = finger_sweep.sweep(start_B, R @ line.d, line.s + overtravel)
            points = (finger_sweep.capsule_points(path.q) - p) @ R
            tips = (path.tips - p) @ R
            reason = "out of reach" if path.blocked else "no hit"
            low = np.flatnonzero((points[:, :, 2] < finger_sweep.RADII).any(axis=1))
            if len(low):
                points, tips, reason = points[:low[0]], tips[:low[0]], "table"
            out.append((points, tips, reason))
        return out

    def _clearance(self, points_N: np.ndarray, radii: np.ndarray, R: np.ndarray,
                   t: np.ndarray) -> np.ndarray:
        """Signed distance minus radius of each of ``points_N`` ((..., 3), radii broadcasting)
        to the object at (R, t); points beyond its bounding sphere get ``inf``."""
        p_O = (points_N - t) @ R
        gap = np.full(p_O.shape[:-1], np.inf)
        near = np.linalg.norm(p_O - self._centre_O, axis=-1) < self._bound + np.max(radii)
        if near.any():
            radii = np.broadcast_to(radii, gap.shape)
            gap[near] = self.obj.signed_distance(p_O[near]) - radii[near]
        return gap

    def descent_interferes(self, error: PoseError) -> bool:
        """Whether the palm, thumb mount or an open finger meets the object at ``error`` while
        the open hand comes down onto the planned pose (a fingertip touch would stop the arm
        short of it; a link or the palm would push the object)."""
        R, t = _pose(error)
        points, radii = self._descent
        if (self._clearance(points, radii, R, t) <= 0.0).any():
            return True
        centre_P = self._R_NP.T @ (R @ self._centre_O + t - self._p_NP)
        return any(np.all(np.abs(centre_P - c) <= half) for c, half in self._boxes)

    def start_overlap(self, error: PoseError, depth: float) -> bool:
        """Whether the open hand at the top of its descent, where a trial starts, reaches more
        than ``depth`` (m) into the object at ``error``: no strategy could act on such a pose."""
        R, t = _pose(_checked("error", error))
        points, radii = self._start
        return bool((self._clearance(points, radii, R, t) < -depth).any())

    def _touch(self, sweeps: list, R: np.ndarray, t: np.ndarray) -> list[Contact | str | None]:
        """Sweep each finger onto the object at (R, t): its contact, the reason it makes none
        (:data:`MISS_REASONS`), or None for a finger without a line. The fingertip stops at the
        first sample at which its capsule meets the object; a link meeting it at or before that
        sample is ``"link"``. The contact is the surface point nearest the fingertip's deepest
        spine point there, with the inward normal at it."""
        outcomes: list[Contact | str | None] = []
        tip = finger_sweep.IS_TIP
        for k, entry in enumerate(sweeps):
            if entry is None:
                outcomes.append(None)
                continue
            points, tips, reason = entry
            gap = self._clearance(points, finger_sweep.RADII, R, t)
            tip_hits = np.flatnonzero((gap[:, tip] <= 0.0).any(axis=1))
            link_hits = np.flatnonzero((gap[:, ~tip] <= 0.0).any(axis=1))
            first = tip_hits[0] if len(tip_hits) else len(gap)
            if len(link_hits) and link_hits[0] <= first:
                outcomes.append("link")
            elif not len(tip_hits):
                outcomes.append(reason)
            else:
                j = np.flatnonzero(tip)[np.argmin(gap[first, tip])]
                point, outward = self.obj.closest_surface_point(((points[first, j] - t) @ R)[None])
                outcomes.append(Contact(self.fingers[k], point[0], -outward[0], tips[first]))
        return outcomes

    # --- the grasp -------------------------------------------------------------------------

    def _grasp(self, error: PoseError, estimate: PoseError | None, sweeps: list,
               replanned: tuple[str, ...]) -> KinematicGrasp:
        R, t = _pose(error)
        outcomes = self._touch(sweeps, R, t)
        contacts = tuple(o if isinstance(o, Contact) else None for o in outcomes)
        made = [c for c in contacts if c is not None]
        if len(made) < 2:
            dq = math.inf
        else:
            dq = float(grasp_quality(self.obj, [c.point for c in made], [c.normal for c in made]))
        reasons = tuple(o for o in outcomes if isinstance(o, str))
        if len(made) < 2 or "link" in reasons or self.descent_interferes(error):
            region = "out"
        else:
            caps = [self._grasp_forces[k] for k, c in enumerate(contacts) if c is not None]
            held = dq < 0.0 and weight_held([c.point for c in made], [c.normal for c in made],
                                            self.obj.friction_fingertip, caps,
                                            mass=self.obj.mass, center=self._centre_O)
            region = "fc" if held else "grasp"
        missed = tuple(f for f, o in zip(self.fingers, outcomes) if isinstance(o, str))
        dropped = tuple(f for f, o in zip(self.fingers, outcomes) if o is None)
        return KinematicGrasp(self.obj.name, error, estimate, self.fingers, contacts, dq, region,
                              missed, reasons, dropped, replanned)

    def simulate_many(self, errors: list[PoseError],
                      estimates: list[PoseError | None] | None = None) -> list[KinematicGrasp]:
        """:meth:`simulate` of each ``errors[k]`` with ``estimates[k]`` (all direct by default).
        Raises ``ValueError`` naming the entry if an error or estimate is not a finite
        :class:`PoseError`, or if the two lists differ in length."""
        errors = [_checked(f"errors[{i}]", e) for i, e in enumerate(errors)]
        estimates = [None] * len(errors) if estimates is None else [
            None if e is None else _checked(f"estimates[{i}]", e) for i, e in enumerate(estimates)]
        if len(estimates) != len(errors):
            raise ValueError(f"estimates must have one entry per error: {len(estimates)} for "
                             f"{len(errors)} errors")
        grasps = []
        for error, estimate in zip(errors, estimates):
            if estimate is None:
                sweeps, replanned = self._planned_sweeps, ()
            else:
                lines, replanned = self.compensated_lines(estimate)
                sweeps = self._sweeps(lines, self.refined_overtravel)
            grasps.append(self._grasp(error, estimate, sweeps, replanned))
        return grasps

    def simulate(self, error: PoseError, *, estimate: PoseError | None = None) -> KinematicGrasp:
        """The grasp with the object off by ``error``; finger-compensated if ``estimate`` is given
        (see :func:`simulate_grasp`)."""
        return self.simulate_many([_checked("error", error)],
                                  [None if estimate is None else _checked("estimate", estimate)])[0]


def simulate_grasp(obj: ObjectModel, plan: GraspPlan, error: PoseError, *,
                   estimate: PoseError | None = None,
                   overtravel: float = OVERTRAVEL) -> KinematicGrasp:
    """The kinematic grasp of ``plan`` on ``obj`` off by ``error`` (see the module docstring).

    Without ``estimate`` the direct grasp: the fingers sweep their planned lines. With it, finger
    compensation: the lines are moved by the estimated error first (out-of-reach targets replaced
    by the nearest reachable surface point). ``overtravel`` (m) is the direct grasp's travel past
    ``E_i`` before a finger counts as missed. Contacts are in the true object frame. Raises
    ``ValueError`` if the plan is for another object, ``overtravel`` is negative, or ``error`` /
    ``estimate`` is not a finite :class:`PoseError`.
    """
    return GraspSimulator(obj, plan, overtravel=overtravel).simulate(error, estimate=estimate)
