"""What the grasp supervisor can compute: finger commands, replanned lines and arm motions.

Everything here works from the plan, the object model, the object's *nominal* pose and the
strategy's own estimates, never from the true pose. Frames: N is the nominal object frame; after
arm compensations totalling ``c`` the hand sits as planned relative to ``N_c = N · T(c)``, the
object frame the strategy now believes in; approach lines (:class:`~adagrasp_drake.
grasp_simulation.ApproachLine`) are expressed there, and reach the finger controller in each
finger's base frame B through the constant ``X_BN_c = (X_OP · X_PB)^-1``. SI units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant

from adagrasp_drake.grasp import forces

from adagrasp_drake.robot import hand
from adagrasp_drake.robot.arm_ik import solve_palm_pose
from adagrasp_drake.robot.arm_motion import straight_palm_waypoints
from adagrasp_drake.robot.approach import OPEN_JOINTS, OPEN_TIP, FingerApproach
from adagrasp_drake.control.finger_control import (
    FingerCommand,
    default_contact_force,
)
from adagrasp_drake.control.messages import HandCommand
from adagrasp_drake.grasp.forces import GraspForceError, commanded_grasp_force
from adagrasp_drake.grasp.kinematic_grasp import ApproachLine, GraspSimulator
from adagrasp_drake.robot.finger_kinematics import reachable_many
from adagrasp_drake.objects import ObjectModel
from adagrasp_drake.grasp.planning import GraspPlan, grasp_quality, inside_a_face
from adagrasp_drake.objects.pose import PoseError
from adagrasp_drake.robot.joints import ARM_JOINTS
from adagrasp_drake.sensing.search import SweptPath

PROBE_ANGLE = math.radians(30.0)
"""A probe's surface normal differs from every planned contact normal by at least this, rad."""
PROBE_DISTANCE = 0.010
"""Length of a probe finger's approach line, m."""
PROBE_SAMPLES = (24, 7)
"""Directions around the object and heights (between 15 % and 85 % of it) of the probe search."""


@dataclass(frozen=True)
class Motion:
    """Arm waypoints (K x 7, rad), the palm pose they end at and the motion's shortest duration
    (s: the palm's path length over its mean speed)."""

    waypoints: np.ndarray
    X_WP: RigidTransform
    duration: float = 0.0


@dataclass(frozen=True)
class RemainingGrasp:
    """What is left of a grasp when some fingers drop out: the Q-distance ``dq`` of the others'
    expected contacts (inf for fewer than two) and their commanded grasp forces (N, one per plan
    finger, 0 for those out; None when no forces within the fingertip limit hold the object)."""

    dq: float
    grasp_forces: tuple[float, ...] | None

    @property
    def holds(self) -> bool:
        """Whether these fingers hold the object: force closure and grasp forces within the
        limit."""
        return self.dq < 0.0 and self.grasp_forces is not None


def synchronised_lead_speeds(leads, lines, lead_speed: float, speed: float) -> list[float]:
    """Each finger's speed (m/s) on its lead leg (``leads``, m: from the open hand to its
    line's start) so that the fingers, going on along their ``lines`` (m, to the expected
    contact) at ``speed``, all reach their expected contacts when the slowest does at
    ``lead_speed``; never slower than ``speed``. A finger that touches first holds its small
    force alone until the others arrive, which pushes a free object (a sphere rolls): arriving
    together keeps that time to what the pose error makes it."""
    leads, lines = np.asarray(leads, float), np.asarray(lines, float)
    on_line = lines / speed
    arrival = float(np.max(leads / lead_speed + on_line))
    spare = arrival - on_line
    return [float(np.clip(lead / t, speed, lead_speed)) if t > 0 and lead > 0 else lead_speed
            for lead, t in zip(leads, spare)]


def remaining_grasp(obj: ObjectModel, fingers, lines, dropped, *, grasp_force_scale: float,
                    min_grasp_force: float) -> RemainingGrasp:
    """The :class:`RemainingGrasp` of the plan fingers ``fingers`` on their approach ``lines``
    (one per finger, N_c frame; None: no line) without the fingers in ``dropped``: the quality of
    the expected contacts ``E`` with inward normals ``d`` under the model's friction, and the
    force distribution (:func:`adagrasp_drake.grasp.forces.grasp_forces`) holding the model's weight
    with them, scaled and bounded as the planned forces are."""
    kept = [i for i, (f, line) in enumerate(zip(fingers, lines))
            if line is not None and f not in dropped]
    if len(kept) < 2:
        return RemainingGrasp(math.inf, None)
    points = np.array([lines[i].E for i in kept])
    normals = np.array([lines[i].d for i in kept])
    dq = float(grasp_quality(obj, points, normals))
    try:
        normal = forces.grasp_forces(points, normals, obj.friction_fingertip, mass=obj.mass,
                                     center=obj.p_OCm).normal_forces
    except GraspForceError:
        return RemainingGrasp(dq, None)
    commanded = [0.0] * len(fingers)
    for i, force in zip(kept, normal):
        commanded[i] = commanded_grasp_force(float(force), grasp_force_scale, min_grasp_force)
    return RemainingGrasp(dq, tuple(commanded))


class GraspActions:
    """The supervisor's toolkit for one planned grasp (see the module docstring).

    ``approach`` gives the fingers' forces, speeds and overtravel
    (:class:`~adagrasp_drake.robot.approach.FingerApproach`); ``together``: reaching fingers
    are timed to arrive together (the state-function strategies; the impedance baseline keeps
    its plain approach).
    """

    def __init__(self, plant: MultibodyPlant, obj: ObjectModel, plan: GraspPlan,
                 X_WO_nominal: RigidTransform, approach: FingerApproach = FingerApproach(),
                 *, together: bool = True):
        contact_force, overtravel = approach.contact_force, approach.overtravel
        self.plant = plant
        self.obj = obj
        self.plan = plan
        self.X_WO_nominal = X_WO_nominal
        self.fingers = plan.finger_names
        self.simulator = GraspSimulator(obj, plan, overtravel=overtravel)
        self._context = plant.CreateDefaultContext()
        self._X_BN = [plan.X_OP.multiply(hand.FINGER_BASES[f]).inverse() for f in self.fingers]
        self._speed = approach.approach_speed
        self._lead_speed = approach.lead_speed
        self._overtravel = overtravel
        self._refined_overtravel = approach.refined_overtravel
        self._together = together
        self._grasp_force_scale = approach.grasp_force_scale
        self._min_grasp_force = approach.min_grasp_force
        self.contact_forces = tuple(max(approach.min_contact_force, (
            min(contact_force, default_contact_force(obj, max(float(f.E[2]), 1e-3), f.d))
            if np.linalg.norm(np.asarray(f.d)[:2]) > 1e-9 else contact_force))
            for f in plan.fingers)
        self.grasp_forces = tuple(
            commanded_grasp_force(f.force, approach.grasp_force_scale, approach.min_grasp_force)
            for f in plan.fingers)
        self.probe = None if obj.rotating else _probe(obj, plan)
        """(finger, ApproachLine in N_c) of a finger the grasp does not use that touches a face
        the planned contacts leave unseen, so that a pre-grasp determines Δx and Δy of a
        non-rotating body (None: not needed or none reachable)."""
        self._probe_X_BN = (None if self.probe is None else
                            plan.X_OP.multiply(hand.FINGER_BASES[self.probe[0]]).inverse())

    # --- fingers -----------------------------------------------------------------------------

    @property
    def planned_lines(self) -> tuple[ApproachLine, ...]:
        return self.simulator.lines

    def _commanded(self, lines, probe: bool, grasp_forces=None) -> list[tuple]:
        """(finger, line, X_BN, contact force, grasp force, is the probe) of every finger with a
        line in ``lines`` (one per plan finger), the probe finger last when ``probe``; the grasp
        forces are ``grasp_forces`` (one per plan finger) or, if None, the planned ones."""
        entries = [(finger, line, X_BN, contact_force, grasp_force, False)
                   for finger, line, X_BN, contact_force, grasp_force
                   in zip(self.fingers, lines, self._X_BN, self.contact_forces,
                          grasp_forces or self.grasp_forces)]
        if probe and self.probe is not None:
            entries.append((*self.probe, self._probe_X_BN, min(self.contact_forces), 0.0, True))
        return [entry for entry in entries if entry[1] is not None]

    def command(self, mode: str, lines, *, grasp: bool = False, probe: str = "",
                released=(), grasp_forces=None, refined: bool = False) -> HandCommand:
        """The hand command putting the plan's fingers in ``mode`` on ``lines`` (one per plan
        finger, N_c frame; None: that finger idles). ``retract`` goes back to the open hand at
        the lead speed; ``reach`` and ``grasp`` come to the lines' starts at the lead speed
        too; ``grasp`` adds the grasp forces (``grasp_forces``, one per plan finger, or the
        planned ones). ``probe`` is the probe finger's mode ("" : idle); the fingers in
        ``released`` retract. ``refined``: the lines are aimed by an estimate, so a finger
        counts as missed after the refined overtravel. In ``reach`` the fingers, which start
        from the open hand, reach their expected contacts together
        (:func:`synchronised_lead_speeds`) unless the actions were made with ``together=False``."""
        commands = {}
        for finger, line, X_BN, contact_force, grasp_force, is_probe in self._commanded(
                lines, bool(probe), grasp_forces):
            finger_mode = probe if is_probe else "retract" if finger in released else mode
            E, d, I = _base_line(X_BN, line)
            if finger_mode == "retract":  # back to the open hand, clear of wherever the object is
                I = OPEN_TIP + hand.FINGERTIP_RADIUS * d
            commands[finger] = FingerCommand(
                finger_mode, E=E, d=d, I=I, contact_force=contact_force,
                grasp_force=grasp_force if grasp and not is_probe else 0.0,
                speed=self._lead_speed if finger_mode == "retract" else self._speed,
                lead_speed=self._lead_speed, overtravel=self.overtravel(refined))
        if mode == "reach" and self._together:
            commands = self._arriving_together(commands)
        return HandCommand(commands)

    def _arriving_together(self, commands: dict) -> dict:
        """``commands`` with the lead speeds of the reaching fingers (all from the open hand)
        set by :func:`synchronised_lead_speeds`: lead legs from the open tip to each tip line's
        start, lines as long as the command's."""
        reaching = {f: c for f, c in commands.items() if c.mode == "reach"}
        if not reaching:
            return commands
        speeds = synchronised_lead_speeds(
            [float(np.linalg.norm(c.tip_line[0] - OPEN_TIP)) for c in reaching.values()],
            [float(np.linalg.norm(c.E - c.I)) for c in reaching.values()], self._lead_speed,
            self._speed)
        return {**commands, **{f: replace(c, lead_speed=v)
                               for (f, c), v in zip(reaching.items(), speeds)}}

    def open_tips(self, lines, probe: bool = False) -> dict[str, np.ndarray]:
        """Each commanded finger's tip centre in the open hand (where ``retract`` goes), B (m)."""
        return {entry[0]: OPEN_TIP for entry in self._commanded(lines, probe)}

    def line_end_tips(self, lines, probe: bool = False) -> dict[str, np.ndarray]:
        """Each commanded finger's tip centre at its expected contact, base frame B (m)."""
        tips = {}
        for finger, line, X_BN, *_ in self._commanded(lines, probe):
            E, d, _ = _base_line(X_BN, line)
            tips[finger] = E - hand.FINGERTIP_RADIUS * d
        return tips

    def overtravel(self, refined: bool = False) -> float:
        """How far (m) past its expected contact a finger goes before it has missed, on lines
        aimed by an estimate (``refined``) or not."""
        return self._refined_overtravel if refined else self._overtravel

    def swept_paths(self, lines, probe: bool, fingers, refined: bool = False
                    ) -> tuple[SweptPath, ...]:
        """Where the ``fingers`` (names) that went their whole line and the overtravel without
        a touch swept their fingertips: each tip centre from its line's start to the overtravel
        (:meth:`overtravel`) past the expected contact, in N_c (m), on ``lines`` (and the
        probe's, if ``probe``)."""
        overtravel = self.overtravel(refined)
        paths = []
        for finger, line, *_ in self._commanded(lines, probe):
            if finger in fingers:
                d, tip = np.asarray(line.d, float), np.asarray(line.tip, float)
                paths.append(SweptPath(tip - line.s * d, tip + overtravel * d,
                                       hand.FINGERTIP_RADIUS, finger))
        return tuple(paths)

    def compensated_lines(self, residual: PoseError) -> tuple[tuple, tuple[str, ...]]:
        """Approach lines replanned for the ``residual`` error in N_c (finger compensation);
        None for a finger with no reachable target. Also the fingers whose target moved."""
        lines, moved = self.simulator.compensated_lines(residual)
        return tuple(lines), moved

    def remaining(self, lines, dropped) -> RemainingGrasp:
        """:func:`remaining_grasp` of this plan on ``lines`` without the fingers ``dropped``."""
        return remaining_grasp(self.obj, self.fingers, lines, dropped,
                               grasp_force_scale=self._grasp_force_scale,
                               min_grasp_force=self._min_grasp_force)

    def open_hand(self) -> dict[str, float]:
        """Start joint angles of the 15 actuated finger joints (rad): every finger nearly straight
        (:data:`OPEN_JOINTS`), so the hand comes down as open as it can be."""
        return {joint: angle for finger in hand.FINGERS
                for joint, angle in zip(hand.FingerNames(finger).actuated_joints, OPEN_JOINTS)}

    # --- arm ---------------------------------------------------------------------------------

    def palm_pose(self, compensation: PoseError) -> RigidTransform:
        """The planned palm pose for the object believed at ``N · T(compensation)``."""
        return self.X_WO_nominal.multiply(compensation.transform()).multiply(self.plan.X_OP)

    def start_arm(self, approach_height: float) -> Motion:
        """The arm's start posture: the palm ``approach_height`` (m) above its planned pose."""
        X = self.palm_pose(PoseError())
        X_up = RigidTransform(X.rotation(), X.translation() + [0.0, 0.0, approach_height])
        q = solve_palm_pose(self.plant, self._context, X_up)
        return Motion(np.array([[q[n] for n in ARM_JOINTS]]), X_up)

    def _palm(self, q_arm) -> RigidTransform:
        for name, value in zip(ARM_JOINTS, q_arm):
            self.plant.GetJointByName(name).set_angle(self._context, float(value))
        return self.plant.GetFrameByName("palm_flange").CalcPoseInWorld(self._context)

    def move(self, q_arm, X_WP_goal: RigidTransform, speed: float) -> Motion:
        """The palm on a straight line from where the arm joints ``q_arm`` (rad, 7) put it to
        ``X_WP_goal`` at a mean ``speed`` (m/s). Raises
        :class:`~adagrasp_drake.robot.arm_ik.ArmIKError` if out of reach."""
        q_start = dict(zip(ARM_JOINTS, map(float, q_arm)))
        distance = np.linalg.norm(X_WP_goal.translation() - self._palm(q_arm).translation())
        waypoints = straight_palm_waypoints(self.plant, self._context, q_start, X_WP_goal)
        return Motion(waypoints[1:], X_WP_goal, float(distance / speed))

    def move_over(self, q_arm, X_WP_goal: RigidTransform, speed: float,
                  clearance: float) -> Motion:
        """The palm up ``clearance`` (m, world z), across at that height and down to
        ``X_WP_goal``, each leg straight, at a mean ``speed`` (m/s): the open hand lifts clear of
        the object before it moves sideways (a straight move would sweep the fingers through
        it). Raises :class:`~adagrasp_drake.robot.arm_ik.ArmIKError` if out of reach."""
        X_start = self._palm(q_arm)
        up = [0.0, 0.0, clearance]
        path = [RigidTransform(X_start.rotation(), X_start.translation() + up),
                RigidTransform(X_WP_goal.rotation(), X_WP_goal.translation() + up), X_WP_goal]
        q_now = dict(zip(ARM_JOINTS, map(float, q_arm)))
        legs, length, here = [], 0.0, X_start.translation()
        for X in path:
            waypoints = straight_palm_waypoints(self.plant, self._context, q_now, X)
            legs.append(waypoints[1:])
            q_now = dict(zip(ARM_JOINTS, waypoints[-1]))
            length += float(np.linalg.norm(X.translation() - here))
            here = X.translation()
        return Motion(np.vstack(legs), X_WP_goal, length / speed)

    def hold(self, q_arm) -> Motion:
        """Stop where the arm joints ``q_arm`` (rad, 7, measured) are now."""
        q = np.asarray(q_arm, dtype=float).reshape(1, -1)
        return Motion(q, self._palm(q[0]))

    def shake(self, q_arm, X_WP: RigidTransform, amplitude: float, speed: float) -> Motion:
        """Out ``amplitude`` (m) along world y and back at a mean ``speed`` (m/s), one spline
        through three postures."""
        q_start = dict(zip(ARM_JOINTS, map(float, q_arm)))
        X_out = RigidTransform(X_WP.rotation(), X_WP.translation() + [0.0, amplitude, 0.0])
        q_out = solve_palm_pose(self.plant, self._context, X_out,
                                seed=[q_start[n] for n in ARM_JOINTS])
        return Motion(np.array([[q_out[n] for n in ARM_JOINTS],
                                [q_start[n] for n in ARM_JOINTS]]), X_WP,
                      2.0 * amplitude / speed)


def _base_line(X_BN: RigidTransform,
               line: ApproachLine) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(E, d, I) of ``line`` in a finger's base frame (``X_BN``), rebuilt from the tip target so
    that the controller's tip-contact convention (tip centre ``E - r d``) holds for pad contacts."""
    d = X_BN.rotation().multiply(np.asarray(line.d, float))
    E = X_BN.multiply(np.asarray(line.tip, float)) + hand.FINGERTIP_RADIUS * d
    return E, d, E - line.s * d


def _probe(obj: ObjectModel, plan: GraspPlan) -> tuple[str, ApproachLine] | None:
    """The probe finger and line of a plan (see ``GraspActions.probe``), or None.

    When the planned contact normals already span the table plane (no two of them within
    PROBE_ANGLE of parallel or antiparallel... i.e. not all on one axis) no probe is needed.
    Otherwise: surface points sampled around the object (PROBE_SAMPLES), kept where the side
    normal is horizontal, differs from every planned normal by PROBE_ANGLE (either sign) and the
    point lies inside a face; of those whose tip centre and line start an unused finger reaches
    at the planned palm pose, the one nearest that finger's open fingertip."""
    normals = np.array([f.d[:2] / max(np.linalg.norm(f.d[:2]), 1e-12) for f in plan.fingers])
    axis = normals[0]
    if np.any(np.abs(normals @ axis) < math.cos(PROBE_ANGLE)):
        return None
    directions, heights = PROBE_SAMPLES
    angles = 2 * np.pi * np.arange(directions) / directions
    z = obj.height * np.linspace(0.15, 0.85, heights)
    far = 2.0 * obj.max_distance_from_com
    centre = np.asarray(obj.p_OCm, float)
    queries = np.array([[centre[0] + far * math.cos(a), centre[1] + far * math.sin(a), h]
                        for a in angles for h in z])
    points, outward = obj.closest_surface_point(queries)
    keep = ((np.abs(outward[:, 2]) < 1e-6)
            & (np.abs(outward[:, :2] @ axis) < math.cos(PROBE_ANGLE))
            & np.array([inside_a_face(obj, p, n) for p, n in zip(points, outward)]))
    best = None
    r = hand.FINGERTIP_RADIUS
    for finger in (f for f in hand.FINGERS if f not in plan.finger_names):
        X_BN = plan.X_OP.multiply(hand.FINGER_BASES[finger]).inverse()
        R, p = X_BN.rotation().matrix(), X_BN.translation()
        tips = points[keep] + r * outward[keep]
        starts = tips + PROBE_DISTANCE * outward[keep]
        ok = reachable_many(tips @ R.T + p) & reachable_many(starts @ R.T + p)
        for i in np.flatnonzero(ok):
            gap = float(np.linalg.norm(starts[i] @ R.T + p - OPEN_TIP))
            if best is None or gap < best[0]:
                n = outward[keep][i]
                best = (gap, finger, ApproachLine(points[keep][i] + PROBE_DISTANCE * n, -n,
                                                  points[keep][i], tips[i], PROBE_DISTANCE))
    return None if best is None else (best[1], best[2])
