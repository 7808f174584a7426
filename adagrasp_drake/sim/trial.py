"""Run one grasp trial and judge it from the simulation: did the object really come up in the hand?

:func:`run_trial` builds the diagram of a :class:`~adagrasp_drake.sim.scenario.Scenario`, simulates
until the supervisor is done (a simulator monitor ends the run, bounded by the sum of the phases'
timeouts), and judges the outcome from the plant's true state, which the strategy never saw (the
object's and the robot's logged poses and the diagram's ``contact_truth`` reading of the plant's
contact results; never the tactile sensor, whose noise, threshold and faults the strategy lives
with, nor the estimator):

* ``object_lift_mm``: the rise of the object's centre of mass from the start of the lift to the end;
* ``slipped``: the object moved more than :data:`SLIP_LIMIT` relative to the palm from the start of
  the hold (once the lift has loaded the fingers) to the end, through the shake;
* ``palm_contact``: a palm or finger link (not a fingertip) pressed on the object with more than
  :data:`PALM_FORCE` from the grasp on;
* ``final_dq``: the Q-distance of the fingertips' actual contacts at the end (their true contact
  points and normals carried into the object's true frame; a fingertip with a dead sensor counts
  if it really presses), with the object's real friction (a ``faults.friction_scale`` below 1
  lowers it);
* ``pregrasp_object_shift_mm``: how far the object's centre of mass moved horizontally from the
  start to the start of the grasp (the push of the approach and the pre-grasp);
* ``tipped``: the object's axis turned more than :data:`TIP_ANGLE` before the grasp (not for
  spheres, which roll).

Success: the supervisor finished the shake, the object rose at least ``lift_mm - LIFT_MARGIN``
and did not slip, no palm contact, ``final_dq < 0``, and the object moved at most
``sequence.max_pregrasp_push_mm`` before the grasp. Where several reasons apply the earliest
cause wins: ``start_overlap`` or ``simulation_failed`` (nothing to judge), then ``tipped`` (for a
trial that failed), then ``pushed``, then the supervisor's own failure (a timeout,
``finger_fault``, ...), then ``dropped``, ``slipped``, ``palm_contact``, ``no_force_closure``.

A simulation that fails (Drake raises, e.g. a contact solver failure, or the state turns NaN, a
speed passes :data:`MAX_SPEED` or two bodies overlap deeper than :data:`MAX_PENETRATION`) ends
the trial with ``simulation_failed`` and Drake's message in the notes, never a traceback. A true
object that already overlaps the open hand at the start (a set-up too low for a tall object far
off its nominal pose) is not simulated: ``start_overlap``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RigidTransform
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import Context, EventStatus

from adagrasp_drake import objects

from adagrasp_drake.robot import hand
from adagrasp_drake.sim.diagram import GraspDiagram, build_grasp_diagram
from adagrasp_drake.sim.identity import scenario_identity
from adagrasp_drake.manifest import run_manifest
from adagrasp_drake.grasp.planning import grasp_quality
from adagrasp_drake.sim.scenario import Scenario
from adagrasp_drake.sim.scene import real_object
from adagrasp_drake.sensing.estimation import PoseErrorEstimate
from adagrasp_drake.control.messages import Phase

SLIP_LIMIT = 0.010
"""Largest motion of the object relative to the palm while lifted, m."""
LIFT_MARGIN = 0.010
"""How much less than the commanded lift the object may rise, m."""
PALM_FORCE = 0.1
"""A non-fingertip hand body pressing the object harder than this is palm contact, N."""
TIP_ANGLE = math.radians(20.0)
"""An object whose vertical axis turns more than this before the grasp has tipped, rad."""
TIME_MARGIN = 1.0
"""Added to the sum of the phases' timeouts for the simulation's upper bound, s."""
MAX_SPEED = 50.0
"""A generalized speed (rad/s or m/s) beyond this means the simulation has blown up."""
MAX_PENETRATION = 0.015
"""Two proximity geometries overlapping deeper than this means the contact has failed, m (in the
paper's sphere and block experiments the deepest overlap, a fingertip in the object, is 1 mm)."""
START_OVERLAP = 0.001
"""The hand and the object overlapping deeper than this at the start is a bad set-up, m."""
PENETRATION_PERIOD = 0.02
"""How often the monitor checks the penetration, s of simulated time."""


@dataclass
class TrialLog:
    """The logged signals of a trial, sampled every ``diagram.LOG_PERIOD`` (arrays: time first)."""

    t: np.ndarray
    signals: dict[str, np.ndarray]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    def phase_names(self) -> list[str]:
        return [Phase.at(int(round(k))).value for k in self.signals["phase"][:, 0]]


@dataclass
class TrialResult:
    """The judged outcome of one trial (see the module docstring); lengths in mm, angles in deg
    as in the JSON. ``estimated_error`` is the last estimate, ``estimates`` all of them (each
    relative to the nominal pose), ``decisions`` the supervisor's answers to them in turn
    ("none", "fingers", "arm", or "search" for a refused estimate that sent the arm searching),
    ``searches`` the compensations the arm searched from (relative to the nominal pose),
    ``compensation`` the highest level used (a search move counts as the arm's), ``manifest``
    what ran the trial (:func:`~adagrasp_drake.manifest.run_manifest`, with the trial's
    identity)."""

    object: str
    strategy: str
    seed: int
    true_error: dict
    estimated_error: dict | None
    compensation: str
    estimates: list[dict]
    decisions: list[str]
    success: bool
    failure_reason: str | None
    final_dq: float | None
    fingers_in_contact: list[str]
    object_lift_mm: float
    pregrasp_object_shift_mm: float
    phases: list[dict]
    palm_contact: bool
    sim_time_s: float
    wall_time_s: float
    searches: list[dict] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    manifest: dict = field(default_factory=dict)

    @property
    def real_time_factor(self) -> float:
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0 else math.inf

    def to_json(self) -> dict:
        """The result as one JSON object (the ``adagrasp grasp --json`` output); a number that
        is not finite (a failed simulation's) is null."""
        return _finite_or_null({
            "object": self.object, "strategy": self.strategy, "seed": self.seed,
            "true_error": self.true_error, "estimated_error": self.estimated_error,
            "compensation": self.compensation, "estimates": self.estimates,
            "decisions": self.decisions, "searches": self.searches, "success": self.success,
            "failure_reason": self.failure_reason, "final_dq": self.final_dq,
            "fingers_in_contact": self.fingers_in_contact,
            "object_lift_mm": self.object_lift_mm,
            "pregrasp_object_shift_mm": self.pregrasp_object_shift_mm,
            "phases": self.phases, "palm_contact": self.palm_contact,
            "sim_time_s": self.sim_time_s, "wall_time_s": round(self.wall_time_s, 3),
            "real_time_factor": round(self.real_time_factor, 3), "notes": self.notes,
            "manifest": self.manifest,
        })


def _finite_or_null(value):
    """``value`` with every non-finite float inside it replaced by None."""
    if isinstance(value, dict):
        return {k: _finite_or_null(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite_or_null(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def time_limit(scenario: Scenario) -> float:
    """Upper bound of a trial's simulated time, s: every phase to its timeout; a pre-grasp
    loop (pre-grasp, estimate, retract, arm move) first and after every arm compensation and
    search, each possibly followed by a finger compensation's loop."""
    s = scenario.sequence
    loop = (s.pregrasp_timeout_s + s.estimate_timeout_s + s.retract_timeout_s
            + s.arm_compensation_timeout_s)
    rounds = 1 + s.max_arm_compensations + s.max_search_moves
    return (s.approach_timeout_s + loop * 2 * rounds
            + s.grasp_timeout_s + 2 * s.lift_timeout_s + s.hold_s + s.shake_timeout_s
            + TIME_MARGIN)


def run_trial(scenario: Scenario, *, meshcat=None, html: str | Path | None = None,
              realtime: bool = False) -> tuple[TrialResult, TrialLog]:
    """Simulate ``scenario`` until its supervisor is done and judge it.

    ``meshcat`` draws the trial live (``realtime`` paces it at the wall clock); ``html`` also
    writes the Meshcat replay there (a Meshcat on localhost is started if none is given).
    Raises ValueError for an invalid scenario.
    """
    finished = simulate_trial(scenario, meshcat=meshcat, html=html, realtime=realtime)
    return finished.result, finished.log


@dataclass
class FinishedTrial:
    """A simulated trial: its judged result, its log, the diagram that ran it (whose plant
    gives the kinematics of the logged states, e.g. for :mod:`adagrasp_drake.sim.golden`) and
    the diagram's context at the end (what :func:`judge` reads besides the log)."""

    result: TrialResult
    log: TrialLog
    grasp: GraspDiagram
    context: Context


def simulate_trial(scenario: Scenario, *, meshcat=None, html: str | Path | None = None,
                   realtime: bool = False, until: float | None = None) -> FinishedTrial:
    """:func:`run_trial`, keeping the diagram. ``until`` (s) stops the simulation there if the
    supervisor is not done by then: a prefix of the trial (for a short check of its first
    phases), judged as failed with ``unfinished``."""
    if html is not None and meshcat is None:
        from adagrasp_drake.sim.visualization import start_meshcat

        meshcat = start_meshcat()
    grasp = build_grasp_diagram(scenario, meshcat=meshcat)
    simulator = Simulator(grasp.diagram)
    ApplySimulatorConfig(scenario.simulator, simulator)
    context = simulator.get_mutable_context()
    supervisor_context = grasp.supervisor.GetMyContextFromRoot(context)

    plant_context = grasp.scene.plant.GetMyContextFromRoot(context)

    scene_graph_context = grasp.scene.scene_graph.GetMyContextFromRoot(context)
    checked = [-math.inf]

    def monitor(root_context):
        problem = health_problem(grasp.scene.plant, plant_context)
        if problem is None and root_context.get_time() >= checked[0] + PENETRATION_PERIOD:
            checked[0] = root_context.get_time()
            problem = penetration_problem(grasp.scene.scene_graph, scene_graph_context)
        if problem is not None:
            return EventStatus.Failed(grasp.scene.plant, problem)
        if grasp.supervisor.memory(supervisor_context).done:
            return EventStatus.ReachedTermination(grasp.supervisor, "the supervisor is done")
        return EventStatus.Succeeded()

    if realtime:
        simulator.set_target_realtime_rate(1.0)
    if html is not None:
        grasp.visualization.start_recording()
    start = time.perf_counter()
    failure = None
    reason = "simulation_failed"
    try:
        simulator.Initialize()
        failure = start_overlap(grasp, context)
        if failure is None:
            simulator.set_monitor(monitor)  # after Initialize: the start is checked just above
            early = until is not None and until < time_limit(scenario)
            simulator.AdvanceTo(until if early else time_limit(scenario))
            if early and not grasp.supervisor.memory(supervisor_context).done:
                failure = f"stopped at t = {context.get_time():.3f} s, before the end"
                reason = "unfinished"
        else:
            reason = "start_overlap"
    except RuntimeError as error:  # a contact solver failure, or the monitor's health check
        failure = " ".join(str(error).split())
    wall = time.perf_counter() - start
    if html is not None:
        grasp.visualization.save_replay(html)
    log = _collect_log(grasp, context)
    if failure is not None:
        log = _finite_rows(log)
    result = judge(grasp, context, log, wall, failure=failure, failure_reason=reason)
    result.manifest = run_manifest(scenario_identity(scenario, grasp.plan))
    return FinishedTrial(result, log, grasp, context)


def _finite_rows(log: TrialLog) -> TrialLog:
    """The samples of ``log`` up to the first one holding a non-finite value."""
    bad = np.zeros(len(log.t), dtype=bool)
    for values in log.signals.values():
        bad |= ~np.all(np.isfinite(values), axis=1)
    keep = int(np.argmax(bad)) if bad.any() else len(log.t)
    keep = max(keep, 1)
    return TrialLog(log.t[:keep], {k: v[:keep] for k, v in log.signals.items()})


def health_problem(plant, plant_context) -> str | None:
    """What is wrong with the plant's state (non-finite values, a speed beyond
    :data:`MAX_SPEED`), or None."""
    x = plant.GetPositionsAndVelocities(plant_context)
    if not np.all(np.isfinite(x)):
        return f"the plant state is not finite at t = {plant_context.get_time():.3f} s"
    speed = float(np.max(np.abs(x[plant.num_positions():]), initial=0.0))
    if speed > MAX_SPEED:
        return (f"a generalized speed reached {speed:.3g} (more than {MAX_SPEED:g} rad/s or "
                f"m/s) at t = {plant_context.get_time():.3f} s: the simulation blew up")
    return None


def deepest_overlap(scene_graph, scene_graph_context, pair_filter=None):
    """(depth m, name, name) of the deepest overlap of two proximity geometries, among the pairs
    of geometry ids ``pair_filter(id_A, id_B)`` accepts (all by default), or None if none."""
    query = scene_graph.get_query_output_port().Eval(scene_graph_context)
    pairs = [pair for pair in query.ComputePointPairPenetration()
             if pair_filter is None or pair_filter(pair.id_A, pair.id_B)]
    deepest = max(pairs, key=lambda pair: pair.depth, default=None)
    if deepest is None:
        return None
    names = query.inspector()
    return deepest.depth, names.GetName(deepest.id_A), names.GetName(deepest.id_B)


def start_overlap(grasp: GraspDiagram, context, limit: float = START_OVERLAP) -> str | None:
    """Whether the true object starts inside the hand (deeper than ``limit``, m): the trial's
    set-up, not the strategy, is then at fault."""
    scene = grasp.scene
    inspector = scene.scene_graph.model_inspector()

    def owner(geometry):
        return scene.plant.GetBodyFromFrameId(inspector.GetFrameId(geometry)).model_instance()

    overlap = deepest_overlap(
        scene.scene_graph, scene.scene_graph.GetMyContextFromRoot(context),
        lambda a, b: {owner(a), owner(b)} == {scene.hand, scene.object_instance})
    if overlap is None or overlap[0] <= limit:
        return None
    depth, a, b = overlap
    return (f"{a} and {b} overlap by {depth * 1000:.1f} mm before the trial starts: the object "
            f"stands inside the open hand; raise sequence.approach_height_mm")


def penetration_problem(scene_graph, scene_graph_context,
                        limit: float = MAX_PENETRATION) -> str | None:
    """The deepest overlap of two proximity geometries if it passes ``limit`` (m), or None."""
    overlap = deepest_overlap(scene_graph, scene_graph_context)
    if overlap is None or overlap[0] <= limit:
        return None
    depth, a, b = overlap
    return (f"{a} and {b} overlap by {depth * 1000:.1f} mm (more than {limit * 1000:g} mm) at "
            f"t = {scene_graph_context.get_time():.3f} s: the contact has failed")


def _collect_log(grasp: GraspDiagram, context) -> TrialLog:
    signals, t = {}, None
    for name, sink in grasp.logs.items():
        data = sink.FindLog(context)
        signals[name] = data.data().T.copy()
        t = data.sample_times().copy() if t is None else t
    return TrialLog(t, signals)


def _first_starts(memory) -> dict[str, float]:
    """When each phase the supervisor went through first began, s."""
    starts: dict[str, float] = {}
    for phase, start, _ in memory.log:
        starts.setdefault(phase.value, start)
    return starts


def _object_poses(log: TrialLog) -> list[RigidTransform]:
    q = log["object_state"][:, :7]
    return [RigidTransform(Quaternion(row[:4] / np.linalg.norm(row[:4])), row[4:7]) for row in q]


def _index_at(log: TrialLog, t: float) -> int:
    return int(min(np.searchsorted(log.t, t - 1e-9), len(log.t) - 1))


def judge(grasp: GraspDiagram, context, log: TrialLog, wall_time: float, *,
          failure: str | None = None, failure_reason: str = "simulation_failed") -> TrialResult:
    """The :class:`TrialResult` of a finished simulation (see the module docstring). With a
    ``failure`` (the simulator's message) the trial failed with ``failure_reason``."""
    scenario = grasp.scenario
    obj = grasp.scene.object_model
    plant = grasp.scene.plant
    memory = grasp.supervisor.memory(grasp.supervisor.GetMyContextFromRoot(context))
    starts = _first_starts(memory)
    poses = _object_poses(log)
    com = np.array([X.multiply(obj.p_OCm) for X in poses])
    end_time = float(context.get_time())

    grasp_start = starts.get("grasp", end_time)
    i1 = _index_at(log, grasp_start)
    shift = float(np.max(np.linalg.norm(com[:i1 + 1, :2] - com[0, :2], axis=1)))
    z0 = poses[0].rotation().col(2)
    tilt = max(math.acos(float(np.clip(X.rotation().col(2) @ z0, -1.0, 1.0)))
               for X in poses[:i1 + 1])

    lift_start = starts.get("lift", end_time)
    k0 = _index_at(log, lift_start)
    lift = float(com[-1, 2] - com[k0, 2])
    palm_frame = plant.GetFrameByName("palm_flange")
    plant_context = plant.CreateDefaultContext()

    def object_in_palm(k):
        plant.SetPositions(plant_context, grasp.scene.arm, log["arm_state"][k, :7])
        X_WP = palm_frame.CalcPoseInWorld(plant_context)
        return X_WP.inverse().multiply(com[k])

    k_hold = _index_at(log, starts.get("hold", end_time))
    slip = float(np.linalg.norm(object_in_palm(len(log.t) - 1) - object_in_palm(k_hold)))
    holding = log.t >= grasp_start
    palm_force = float(np.max(log["true_hand_object_force"][holding, 0], initial=0.0))
    palm_contact = palm_force > PALM_FORCE

    faults = scenario.faults
    simulated = real_object(obj, mass_scale=faults.mass_scale,
                            friction_scale=faults.friction_scale)
    fingers, dq = _final_contacts(grasp, log, poses[-1], plant, plant_context, simulated)
    fault_text = _fault_text(faults)
    lift_target = scenario.sequence.lift_mm / 1000.0
    reason = memory.outcome if memory.phase is Phase.FAILED else None
    if failure is not None:
        reason = failure_reason
    elif reason is None:
        if lift < 0.5 * lift_target:
            reason = "dropped"
        elif lift < lift_target - LIFT_MARGIN or slip > SLIP_LIMIT:
            reason = "slipped"
        elif palm_contact:
            reason = "palm_contact"
        elif dq is None or dq >= 0.0:
            reason = "no_force_closure"
    if failure is None and shift > scenario.sequence.max_pregrasp_push_mm / 1000.0:
        reason = "pushed"  # the grasp ran on a stale estimate, whatever came of it
    if (reason is not None and failure is None and tilt > TIP_ANGLE
            and not isinstance(obj, objects.Sphere)):
        reason = "tipped"  # a sphere rolls: its turn is no tipping
    estimate = memory.estimates[-1] if memory.estimates else None
    compensation = ("arm" if {"arm", "search"} & set(memory.compensations) else
                    "finger" if "finger" in memory.compensations else "none")
    error = grasp.scene.pose_error
    return TrialResult(
        object=obj.name, strategy=scenario.strategy, seed=scenario.seed,
        true_error=_error_json(error.dx, error.dy, error.dtheta),
        estimated_error=None if estimate is None else estimate_json(estimate),
        compensation=compensation,
        estimates=[estimate_json(e) for e in memory.estimates],
        decisions=list(memory.decisions),
        searches=[_error_json(e.dx, e.dy, e.dtheta) for e in memory.searches],
        success=reason is None, failure_reason=reason,
        final_dq=None if dq is None else round(dq, 6), fingers_in_contact=fingers,
        object_lift_mm=round(lift * 1000.0, 2), pregrasp_object_shift_mm=round(shift * 1000, 2),
        phases=[{"name": p.value, "start": round(a, 3), "end": round(b, 3)}
                for p, a, b in memory.log]
        + [{"name": memory.phase.value, "start": round(memory.phase_start, 3),
            "end": round(end_time, 3)}],
        palm_contact=palm_contact, sim_time_s=round(end_time, 3), wall_time_s=wall_time,
        notes=list(memory.notes) + ([f"{failure_reason.replace('_', ' ')}: {failure}"]
                                    if failure else [])
        + [f"compensations: {', '.join(memory.compensations) or 'none'}",
                                    f"tilt before the grasp {math.degrees(tilt):.1f} deg",
                                    f"slip in the hand {slip * 1000:.1f} mm"]
        + ([f"faults injected: {fault_text}"] if fault_text else []))


def _fault_text(faults) -> str:
    """The scenario's injected faults in words ("" if none)."""
    parts = [f"dead tactile sensor: {', '.join(faults.dead_sensor_fingers)}"
             if faults.dead_sensor_fingers else "",
             f"stuck: {', '.join(faults.stuck_fingers)}" if faults.stuck_fingers else "",
             f"friction x{faults.friction_scale:g}" if faults.friction_scale != 1.0 else "",
             f"mass x{faults.mass_scale:g}" if faults.mass_scale != 1.0 else ""]
    return "; ".join(part for part in parts if part)


def _error_json(dx: float, dy: float, dtheta: float, unseen=()) -> dict:
    """mm and degrees; the ``unseen`` components are null."""
    return {"dx_mm": None if "dx" in unseen else round(dx * 1000.0, 3),
            "dy_mm": None if "dy" in unseen else round(dy * 1000.0, 3),
            "dtheta_deg": None if "dtheta" in unseen else round(math.degrees(dtheta), 3)}


def estimate_json(estimate: PoseErrorEstimate) -> dict:
    """An estimate as the trial reports it: mm and degrees, null where the contacts could not see
    the component (it holds 0, or the compensation already made, and is no estimate), so that
    no report counts it as one."""
    return _error_json(estimate.dx, estimate.dy, estimate.dtheta, estimate.unseen)


def _final_contacts(grasp: GraspDiagram, log: TrialLog, X_WO: RigidTransform, plant,
                    plant_context, simulated) -> tuple[list[str], float | None]:
    """The fingers touching at the end and the Q-distance of their contacts on the ``simulated``
    object (None if < 2)."""
    k = len(log.t) - 1
    plant.SetPositions(plant_context, grasp.scene.arm, log["arm_state"][k, :7])
    n_hand = plant.num_positions(grasp.scene.hand)
    plant.SetPositions(plant_context, grasp.scene.hand, log["hand_state"][k, :n_hand])
    p_FC = log["true_p_FC"][k].reshape(-1, 3)
    n_F = log["true_n_F"][k].reshape(-1, 3)
    X_OW = X_WO.inverse()
    names, points, normals = [], [], []
    for i, finger in enumerate(hand.FINGERS):
        if log["true_in_contact"][k, i] < 0.5:
            continue
        X_WF = plant.GetFrameByName(hand.FingerNames(finger).tip_frame).CalcPoseInWorld(
            plant_context)
        names.append(finger)
        points.append(X_OW.multiply(X_WF.multiply(p_FC[i])))
        normal = X_OW.rotation().multiply(X_WF.rotation().multiply(n_F[i]))
        normals.append(-normal / np.linalg.norm(normal))
    if len(points) < 2:
        return names, None
    return names, float(grasp_quality(simulated, np.array(points), np.array(normals)))

