"""Kinematic grasp simulation: where planned fingers touch an object that is not where expected.

This is the paper's kinematic grasp simulation, the model behind the grasp-quality maps
(:mod:`adagrasp_drake.grasp.maps`). The hand stands still at the planned palm pose ``plan.X_OP``
in the *nominal* object frame N; the object stands at its true pose ``X_NO = error.transform()``.
Each finger moves its contact point on a straight line from ``I_i`` along ``d_i`` (through ``E_i``
and on for ``overtravel``) until it meets the true surface, found exactly with
:meth:`ObjectModel.ray_intersection` on the line carried into the true frame O. The finger
translates along the line, so its tip centre at the hit is ``tip_at_contact + (hit - E_i)``; if
that point is outside the finger's workspace, or the line meets nothing within its travel, the
finger *misses*. No dynamics: a touching finger does not push the object.

With an ``estimate`` of the error (finger compensation) every line is first moved with the
estimated object, ``E' = T(ê) E``, ``d' = R(ê) d``, ``I' = T(ê) I`` (tip targets likewise). A
replanned line whose tip target or start lies outside the workspace is replaced by one to the
nearest surface point of the estimated object whose tip centre ``p + r n`` and start
``p + (r + s) n`` are both reachable (``r`` the fingertip radius, ``s`` the finger's planned
approach distance, ``n`` the outward normal): a local search described in
:meth:`GraspSimulator.nearest_reachable_line`. A finger for which the search finds no such point
is *dropped*: it stays open and the grasp goes on with the others.

Regions: "out" on interference (below), else "fc" when every finger that has a target touches
and the Q-distance of the contacts is negative, else "grasp".

Interference (region "out"): the palm and thumb-mount boxes, sampled on their surfaces at
:data:`PALM_SAMPLE_SPACING`, against the true object's signed distance (a sample inside, or the
object's centre of mass inside a box), and each fingertip at its start: the spine point
``I_i - r d_i`` (the fingertip capsule's point nearest the object, as the planner places it) and
the tip centre ``tip_at_contact + (I_i - E_i)``, each a sphere of radius ``r`` that must not
overlap the true object. On a flat face that is "``I_i`` inside the object"; testing ``I_i``
itself against the fingertip radius would reject the plan at zero error, whose approach
distances can be shorter than ``r``. The table and the finger links are not checked (they do not
move relative to each other here). Contacts and dq are computed for "out" grasps too. All lengths
in m, angles in rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adagrasp_drake.robot import hand
from adagrasp_drake.robot.finger_kinematics import reachable_many
from adagrasp_drake.objects import ObjectModel
from adagrasp_drake.grasp.planning import GraspPlan, grasp_quality
from adagrasp_drake.objects.pose import PoseError

MISS_REASONS = ("no hit", "out of reach")
"""Why a finger misses: its line meets the true surface not at all, only beyond the overtravel,
or from inside; its tip centre at the hit is outside the workspace."""

REGIONS = ("out", "grasp", "fc")
"""The regions of a grasp: interference ("out"); contacts without force closure or with a finger
missing ("grasp"); every finger that has a target in contact and ``dq < 0`` ("fc")."""

OVERTRAVEL = 0.02
"""The quality maps' travel past the expected contact before a finger counts as missed, m: the
maps, the robust quality and the compensation table read it from here. A simulated trial's
fingers go 30 mm past (``FingerApproach.overtravel`` in the control layer, which also gives
the trial's own kinematic replanning); the two figures differ today."""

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
    compensation found no reachable target for it and left it out of the grasp (``dropped``: the
    grasp then goes on with the other fingers, which are all its region asks for).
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

    Precomputes the palm samples in N, the finger base frames and the nominal approach lines, so a
    grasp-quality map pays for them once; :meth:`simulate_many` checks the interference of all its
    errors in one vectorised pass. ``overtravel`` (m, >= 0) is the travel past ``E_i`` before a
    finger counts as missed. Raises ``ValueError`` if the plan is for another object or
    ``overtravel`` is negative or NaN.
    """

    def __init__(self, obj: ObjectModel, plan: GraspPlan, *, overtravel: float = OVERTRAVEL):
        if plan.object_name != obj.name:
            raise ValueError(f"plan is for {plan.object_name!r}, not for the object {obj.name!r}")
        if (isinstance(overtravel, bool) or not isinstance(overtravel, (int, float))
                or not math.isfinite(overtravel) or overtravel < 0.0):
            raise ValueError(f"overtravel must be a finite number >= 0 m, got {overtravel!r}")
        self.obj = obj
        self.plan = plan
        self.overtravel = float(overtravel)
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

    @property
    def lines(self) -> tuple[ApproachLine, ...]:
        """The planned approach lines of the plan's fingers, in plan order (N frame)."""
        return self._lines

    # --- reachability and lines ------------------------------------------------------------

    def reachable(self, k: int, tips_N) -> np.ndarray:
        """Whether finger ``k`` of the plan can put its tip centre at each of ``tips_N`` ((N, 3)
        or (3,), N frame, m): ``FINGER.is_reachable`` in the finger's base frame, vectorised."""
        R, p = self._X_BN[k]
        return reachable_many(np.asarray(tips_N, float).reshape(-1, 3) @ R.T + p)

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

    # --- interference ----------------------------------------------------------------------

    def _points_interfere(self, points_N: np.ndarray, errors: list[PoseError],
                          margin: float) -> np.ndarray:
        """(K,) whether any of ``points_N`` ((K, M, 3), or (M, 3) for all) lies inside the object
        at ``errors[k]`` or within ``margin`` of it. Points beyond the object's bounding sphere
        about its centre of mass are skipped without a distance query."""
        K = len(errors)
        R = np.stack([_rz(e.dtheta) for e in errors])
        t = np.array([[e.dx, e.dy, 0.0] for e in errors])
        points_N = np.broadcast_to(points_N, (K,) + points_N.shape[-2:])
        centre_N = np.einsum("kij,j->ki", R, self._centre_O) + t
        near = np.linalg.norm(points_N - centre_N[:, None, :], axis=2) < self._bound + margin
        hit = np.zeros(K, dtype=bool)
        ks, ms = np.nonzero(near)
        if len(ks):
            p_O = np.einsum("kji,kj->ki", R[ks], points_N[ks, ms] - t[ks])  # R^T (p_N - t)
            hit[np.unique(ks[self.obj.signed_distance(p_O) < margin])] = True
        return hit

    def interference(self, errors: list[PoseError],
                     lines: list[list[ApproachLine | None]] | None = None) -> np.ndarray:
        """(K,) True where the palm or a fingertip at its start interferes with the object at
        ``errors[k]`` (see the module docstring). ``lines[k]`` are the approach lines of error k
        (the plan's by default; compensated grasps start elsewhere; None lines are skipped)."""
        out = self._points_interfere(self._palm_N, errors, 0.0)
        for k, error in enumerate(errors):
            R, t = _pose(error)
            centre_P = self._R_NP.T @ (R @ self._centre_O + t - self._p_NP)
            out[k] |= any(np.all(np.abs(centre_P - c) <= half) for c, half in self._boxes)
        if lines is None:
            lines = [self._lines] * len(errors)
        far = np.full(3, np.inf)
        starts = np.array([[(far, far) if line is None
                            else (line.I - self.radius * line.d, line.tip + (line.I - line.E))
                            for line in per_error] for per_error in lines])
        return out | self._points_interfere(starts.reshape(len(errors), -1, 3), errors, self.radius)

    # --- the grasp -------------------------------------------------------------------------

    def _touch(self, lines: list[ApproachLine | None], R: np.ndarray, t: np.ndarray
               ) -> list[Contact | str | None]:
        """Move each finger along its line onto the object at (R, t): its contact, the reason it
        misses (:data:`MISS_REASONS`), or None for a finger without a line.

        The contact normal is the hit face's, except where the hit is the closest surface point of
        the fingertip's spine point ``hit - r d`` (a square-on hit, or an edge or vertex, where the
        face normal is not defined): there it is the direction from the hit to that point, the
        normal of a rounded fingertip touching there (and the planner's choice at ``E_i``).
        """
        hits = []
        for line in lines:
            hit = None
            if line is not None:
                hit = self.obj.ray_intersection(R.T @ (line.I - t), R.T @ line.d)
                if hit is not None and (hit.from_inside or hit.t > line.s + self.overtravel):
                    hit = None
            hits.append(hit)
        tips = [np.zeros(3) if hit is None else line.tip + (line.I + hit.t * line.d - line.E)
                for line, hit in zip(lines, hits)]
        reachable = self._reachable_each(tips)[:, 0]
        outcomes: list[Contact | str | None] = []
        for k, (line, hit, tip) in enumerate(zip(lines, hits, tips)):
            if line is None:
                outcomes.append(None)
            elif hit is None:
                outcomes.append("no hit")
            elif not reachable[k]:
                outcomes.append("out of reach")
            else:
                d_O = R.T @ line.d
                outward = np.array(hit.normal)
                closest, normal = self.obj.closest_surface_point(hit.point - self.radius * d_O)
                if np.linalg.norm(closest - hit.point) <= 1e-9:
                    outward = normal
                outcomes.append(Contact(self.fingers[k], np.array(hit.point), -outward, tip))
        return outcomes

    def _grasp(self, error: PoseError, estimate: PoseError | None, lines, replanned,
               out: bool) -> KinematicGrasp:
        R, t = _pose(error)
        outcomes = self._touch(lines, R, t)
        contacts = tuple(o if isinstance(o, Contact) else None for o in outcomes)
        made = [c for c in contacts if c is not None]
        if len(made) < 2:
            dq = math.inf
        else:
            dq = float(grasp_quality(self.obj, [c.point for c in made], [c.normal for c in made]))
        missed = tuple(f for f, o in zip(self.fingers, outcomes) if isinstance(o, str))
        dropped = tuple(f for f, o in zip(self.fingers, outcomes) if o is None)
        if out:
            region = "out"
        elif not missed and dq < 0.0:
            region = "fc"
        else:
            region = "grasp"
        return KinematicGrasp(self.obj.name, error, estimate, self.fingers, contacts, dq, region,
                              missed, tuple(o for o in outcomes if isinstance(o, str)), dropped,
                              replanned)

    def simulate_many(self, errors: list[PoseError],
                      estimates: list[PoseError | None] | None = None) -> list[KinematicGrasp]:
        """:meth:`simulate` of each ``errors[k]`` with ``estimates[k]`` (all direct by default),
        the interference of all of them checked in one vectorised pass. Raises ``ValueError``
        naming the entry if an error or estimate is not a finite :class:`PoseError`, or if the two
        lists differ in length."""
        errors = [_checked(f"errors[{i}]", e) for i, e in enumerate(errors)]
        estimates = [None] * len(errors) if estimates is None else [
            None if e is None else _checked(f"estimates[{i}]", e) for i, e in enumerate(estimates)]
        if len(estimates) != len(errors):
            raise ValueError(f"estimates must have one entry per error: {len(estimates)} for "
                             f"{len(errors)} errors")
        if not errors:
            return []
        plans = [(list(self._lines), ()) if e is None else self.compensated_lines(e)
                 for e in estimates]
        out = self.interference(errors, [lines for lines, _ in plans])
        return [self._grasp(error, estimate, lines, replanned, bool(o))
                for error, estimate, (lines, replanned), o in zip(errors, estimates, plans, out)]

    def simulate(self, error: PoseError, *, estimate: PoseError | None = None) -> KinematicGrasp:
        """The grasp with the object off by ``error``; finger-compensated if ``estimate`` is given
        (see :func:`simulate_grasp`)."""
        return self.simulate_many([_checked("error", error)],
                                  [None if estimate is None else _checked("estimate", estimate)])[0]


def simulate_grasp(obj: ObjectModel, plan: GraspPlan, error: PoseError, *,
                   estimate: PoseError | None = None,
                   overtravel: float = OVERTRAVEL) -> KinematicGrasp:
    """The kinematic grasp of ``plan`` on ``obj`` off by ``error`` (see the module docstring).

    Without ``estimate`` the direct grasp: the fingers follow their planned lines. With it, finger
    compensation: the lines are moved by the estimated error first (out-of-reach targets replaced
    by the nearest reachable surface point). ``overtravel`` (m) is the travel past ``E_i`` before a
    finger counts as missed. Contacts are in the true object frame; a region is "fc" only when every
    finger with a target (for the direct grasp every planned finger) touches and ``dq < 0``.
    Raises ``ValueError`` if the plan is for another object, ``overtravel`` is negative, or
    ``error`` / ``estimate`` is not a finite :class:`PoseError`.
    """
    return GraspSimulator(obj, plan, overtravel=overtravel).simulate(error, estimate=estimate)
