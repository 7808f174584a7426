"""Hybrid impedance/force control of one finger and its state function (our reconstruction).

Pure math, no Drake systems:
:class:`adagrasp_drake.systems.finger_controller.HybridFingerController` packs one
:class:`FingerState` per finger into its discrete state and calls :func:`step` at the controller
rate. Everything is in the finger's base frame B (``{finger}_base``), SI units.

Conventions
-----------
A :class:`FingerCommand` gives the approach line of the *contact point*: start ``I``, expected
contact ``E``, push direction ``d`` (unit, the inward surface normal at ``E``). The controller
tracks the fingertip centre, which touches a surface with normal ``-d`` at the point of its rounded
tip facing ``d``, so the tracked line is the command's shifted by ``-FINGERTIP_RADIUS d``.

Control laws (docs/method.md, section 2), per controller period ``h``:

* reach (``s = 0``): a reference ``x_d`` moves at ``speed`` along the path (the current point, then
  ``I``, then on through ``E`` for ``overtravel``); position-based impedance (admittance)
  ``M ë + B ė + K e = F_ext`` with ``F_ext = -F_n d`` (the measured normal force pushing the
  finger back) gives the commanded point ``x_c = x_d + e``.
* contact (``s = 1``, force control): ``x_c = x_touch + (C_d k_p e_f + ξ) d``,
  ``ξ <- ξ + C_d k_i e_f h``, ``e_f = F_c - F_n``. ``C_d`` (m/N) is the compliance along ``d`` of
  the position loop and fingertip, so ``k_p`` is dimensionless and ``1 / k_i`` is the force loop's
  time constant whatever the finger and its posture.
* grasp (``s = 2``): impedance with the target inside the object, the equivalent of
  ``E + (F_g / K) d`` with two choices. The stiffness is the finger's own along d (the position
  loop's compliance ``C_q = J K_p^-1 J^T`` in series with the skin), so the grasp force comes
  from the position loop's stiffness and needs no force feedback: feeding the measured force into
  an admittance here oscillated against a welded block (the position loop is far slower than the
  sampled force). And the target is measured from the fingertip where it touched, which stays
  right under a pose error (from ``E`` under ``impedance_only``): ``x_t = x_touch +
  (C_q F_g + δ(F_g) - δ(F_touch)) d``, ``δ`` the skin's penetration. The commanded point goes
  there from where it was, without a step, critically damped over ``grasp_time``.
* the commanded point goes through the closed-form finger IK to joint targets for the plant's
  implicit PD (the position loop); ``v_d = J^-1 ẋ_c``.

State function: ``0 -> 1`` after ``debounce`` consecutive samples with ``F_n >= F_on`` (the
reference stops at the first such sample, so the finger does not press on while debouncing);
``1 -> 0`` after ``lost_samples`` consecutive samples with ``F_n < F_off`` (back to reach, from
where the finger is); ``1 -> 2`` only on the grasp command; ``-1`` when the reference reaches the
end of the overtravel without contact or the next commanded point is out of the finger's reach
(the finger then holds its last reachable point). ``impedance_only`` (the baseline strategy) never
switches: the finger goes under impedance straight to the planned contact point and ``s`` stays 0
until the grasp command. ``idle`` holds the commanded point (or, in contact, keeps holding F_c);
``retract`` goes back to the line's start (its fingertip by a linear joint motion, which keeps
it in the workspace) with ``s = 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from adagrasp_drake.robot.approach import FingerApproach, check_positive
from adagrasp_drake.robot import hand
from adagrasp_drake.robot.hand import MAX_FINGERTIP_FORCE
from adagrasp_drake.robot.finger_kinematics import FINGER, UnreachableError

MODES = ("idle", "reach", "grasp", "retract")
"""Finger modes commanded by the supervisor (distinct from the supervisor's phases)."""

FREE, CONTACT, GRASP, MISSED = 0, 1, 2, -1
"""Values of the state function ``s_i``."""

_STANDARD_GRAVITY = 9.81


def _finite_vector(value, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"finger command {name} must be 3 finite numbers (m), got {value!r}")
    return arr


def _force(value, name: str, upper: float = math.inf) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"finger command {name} must be a number in [0, {upper}] N, "
                         f"got {value!r}") from None
    if not math.isfinite(number) or number < 0 or number > upper:
        raise ValueError(f"finger command {name} must be a finite number in [0, {upper}] N, "
                         f"got {value!r}")
    return number


@dataclass(frozen=True)
class FingerCommand:
    """What the supervisor asks of one finger, in that finger's base frame B (m, N, m/s).

    ``E`` expected contact point, ``d`` unit push direction (inward normal at ``E``), ``I`` start of
    the contact point's approach line, ``contact_force`` F_c held in contact, ``grasp_force`` F_g
    (at most the 10 N fingertip limit), ``speed`` along the line, ``lead_speed`` on the way from
    where the finger is to the line's start (None: ``speed``; touches are detected there too),
    ``overtravel`` past ``E`` before the finger counts as missed. Raises ValueError naming the
    offending field.

    The touch itself is an impact the controller cannot soften (the reflected rotor inertia puts
    about 0.3 kg at the fingertip): at 10 mm/s a finger hitting a welded block peaked at 0.2-0.3 N
    before any sample could stop it; at the default 4 mm/s the peak stays near 0.1 N.
    """

    mode: str = "idle"
    E: np.ndarray = field(default_factory=lambda: np.zeros(3))
    d: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))
    I: np.ndarray = field(default_factory=lambda: np.zeros(3))
    contact_force: float = FingerApproach.contact_force
    grasp_force: float = 0.0
    speed: float = FingerApproach.approach_speed
    overtravel: float = FingerApproach.overtravel
    lead_speed: float | None = None

    def __post_init__(self):
        if self.mode not in MODES:
            raise ValueError(f"finger command mode must be one of {MODES}, got {self.mode!r}")
        for name in ("E", "I"):
            object.__setattr__(self, name, _finite_vector(getattr(self, name), name))
        d = _finite_vector(self.d, "d")
        if abs(np.linalg.norm(d) - 1.0) > 1e-6:
            raise ValueError(f"finger command d must be a unit vector (|d| = 1 within 1e-6), "
                             f"got |d| = {np.linalg.norm(d):.6g}")
        object.__setattr__(self, "d", d)
        object.__setattr__(self, "contact_force", _force(self.contact_force, "contact_force"))
        object.__setattr__(self, "grasp_force",
                           _force(self.grasp_force, "grasp_force", MAX_FINGERTIP_FORCE))
        if self.lead_speed is None:
            object.__setattr__(self, "lead_speed", self.speed)
        for name, upper in (("speed", 1.0), ("overtravel", 0.1), ("lead_speed", 1.0)):
            value = float(getattr(self, name))
            if not math.isfinite(value) or value <= 0 or value > upper:
                raise ValueError(f"finger command {name} must be in (0, {upper}], got {value!r}")
            object.__setattr__(self, name, value)

    def speed_at(self, state: FingerState) -> float:
        """The reference's speed (m/s) at ``state``'s arc length: ``lead_speed`` on the path's
        first leg (to the line's start), ``speed`` on the line."""
        first = math.dist(state.p1.tolist(), state.p0.tolist())
        return self.lead_speed if state.sigma < first else self.speed

    @property
    def tip_line(self) -> tuple[np.ndarray, np.ndarray]:
        """The fingertip centre's start and expected-contact points (I, E shifted by -r d), m."""
        shift = hand.FINGERTIP_RADIUS * self.d
        return self.I - shift, self.E - shift


@dataclass(frozen=True)
class ControlGains:
    """Gains and thresholds of the hybrid controller (SI units).

    ``stiffness``/``damping``/``mass``: the Cartesian impedance K (N/m), B (N·s/m), M (kg).
    ``force_kp`` (dimensionless) and ``force_ki`` (1/s): the force loop on top of the compliance
    estimate; ``tip_compliance`` (m/N) the fingertip skin's share of it at
    ``tip_reference_force`` (N), scaled as ``F^-1/2`` (a rounded hydroelastic tip pressed on a flat
    face gives a force growing with the square of the penetration). ``on_force``/``off_force``
    (N): touch and release thresholds (the touch threshold used is at most ``touch_fraction`` of
    F_c, and at least ``touch_floor``, the lowest the sensor's force noise allows);
    ``debounce`` and ``lost_samples``: consecutive samples needed to switch 0 -> 1 and 1 -> 0.
    ``grasp_time`` (s): the commanded point settles (critically damped, to 2 %) on the grasp
    target in this time (on a welded block 0.2 s overshot a 2 N grasp by 15 %, the impedance's
    own 30 ms by 40 %).

    The defaults were tuned in simulation (welded block, 2 ms controller and tactile periods,
    4 mm/s approach): the impedance is critically damped; ``force_kp = 0`` because a proportional
    part (0.2) made the 2 ms-sampled force loop oscillate at about 25 Hz, and ``force_ki = 25``
    oscillated at 5 N, while 10 held 0.1, 0.5 and 5 N within 4 % and 1 % std.
    """

    stiffness: float = 500.0
    damping: float = 14.0
    mass: float = 0.1
    force_kp: float = 0.0
    force_ki: float = 10.0
    tip_compliance: float = 6.0e-4
    tip_reference_force: float = 0.1
    on_force: float = 0.05
    off_force: float = 0.02
    touch_fraction: float = 0.3
    touch_floor: float = 0.0
    grasp_time: float = 0.2
    debounce: int = 3
    lost_samples: int = 50

    def __post_init__(self):
        check_positive(self, "control gain", may_be_zero=("force_kp", "touch_floor"))
        if self.off_force >= self.on_force:
            raise ValueError(f"control gain off_force ({self.off_force}) must be below on_force "
                             f"({self.on_force})")

    def touch_threshold(self, contact_force: float) -> float:
        """F_on for a contact force setpoint F_c (N): ``on_force``, at most
        ``touch_fraction F_c``, at least ``touch_floor``."""
        if contact_force > 0:
            return max(self.touch_floor, min(self.on_force, self.touch_fraction * contact_force))
        return max(self.touch_floor, self.on_force)

    def contact_compliance(self, force: float) -> float:
        """The fingertip skin's compliance (m/N) at a contact force (N), at least 1 mN."""
        return self.tip_compliance * math.sqrt(self.tip_reference_force / max(force, 1e-3))

    def skin_penetration(self, force: float) -> float:
        """How far (m) the fingertip skin is pressed in at a contact force (N): the integral of
        :meth:`contact_compliance`, ``2 C_skin sqrt(F_ref F)``."""
        return 2.0 * self.tip_compliance * math.sqrt(self.tip_reference_force * max(force, 0.0))

    def release_threshold(self, contact_force: float) -> float:
        """F_off (N): ``off_force``, at most ``F_c / 10`` (a rebound after the touch stays
        above)."""
        return min(self.off_force, 0.1 * contact_force) if contact_force > 0 else self.off_force


@dataclass
class FingerState:
    """One finger's controller memory (packed into the LeafSystem's discrete state).

    ``mode`` index into MODES (-1: not started), ``s`` state function, the path (three waypoints,
    its length and the reference's arc length ``sigma``; with ``joint_leg`` the first leg follows
    a linear joint motion from ``q0`` to ``q1``), the impedance displacement ``e``/``e_dot``,
    the force integrator ``xi`` (m), the touch point ``x_touch``, debounce counters, the command's
    line (for change detection), and the outputs: commanded point ``x_c`` and its velocity,
    joint targets ``q_c``/``v_c``.
    """

    mode: float = -1.0
    s: float = FREE
    sigma: float = 0.0
    length: float = 0.0
    p0: np.ndarray = field(default_factory=lambda: np.zeros(3))
    p1: np.ndarray = field(default_factory=lambda: np.zeros(3))
    p2: np.ndarray = field(default_factory=lambda: np.zeros(3))
    e: np.ndarray = field(default_factory=lambda: np.zeros(3))
    e_dot: np.ndarray = field(default_factory=lambda: np.zeros(3))
    xi: float = 0.0
    x_touch: np.ndarray = field(default_factory=lambda: np.zeros(3))
    on_count: float = 0.0
    off_count: float = 0.0
    joint_leg: float = 0.0
    q0: np.ndarray = field(default_factory=lambda: np.zeros(3))
    q1: np.ndarray = field(default_factory=lambda: np.zeros(3))
    line: np.ndarray = field(default_factory=lambda: np.zeros(6))
    x_c: np.ndarray = field(default_factory=lambda: np.zeros(3))
    xdot_c: np.ndarray = field(default_factory=lambda: np.zeros(3))
    q_c: np.ndarray = field(default_factory=lambda: np.zeros(3))
    v_c: np.ndarray = field(default_factory=lambda: np.zeros(3))

    _LAYOUT = (("mode", 1), ("s", 1), ("sigma", 1), ("length", 1), ("p0", 3), ("p1", 3),
               ("p2", 3), ("e", 3), ("e_dot", 3), ("xi", 1), ("x_touch", 3), ("on_count", 1),
               ("off_count", 1), ("joint_leg", 1), ("q0", 3), ("q1", 3), ("line", 6),
               ("x_c", 3), ("xdot_c", 3), ("q_c", 3), ("v_c", 3))
    SIZE = sum(n for _, n in _LAYOUT)

    @classmethod
    def offsets(cls) -> dict[str, int]:
        """Where each field starts in the packed vector."""
        starts, i = {}, 0
        for name, n in cls._LAYOUT:
            starts[name] = i
            i += n
        return starts

    def pack(self) -> np.ndarray:
        """The packed vector, in the order of ``_LAYOUT``."""
        return np.concatenate([[getattr(self, name)] if n == 1 else getattr(self, name)
                               for name, n in self._LAYOUT])

    def copy(self) -> FingerState:
        return FingerState(**{k: v.copy() if isinstance(v, np.ndarray) else v
                              for k, v in vars(self).items()})

    @classmethod
    def unpack(cls, x) -> FingerState:
        """A state from a packed vector; its arrays are views of one fresh copy of ``x``."""
        x = np.array(x, dtype=float)
        numbers = x.tolist()
        return cls(**{name: numbers[i] if n == 1 else x[i:i + n] for name, i, n in _FIELDS})


_FIELDS = tuple((name, FingerState.offsets()[name], n) for name, n in FingerState._LAYOUT)
"""Each field's name, start and size in the packed vector."""


def _det3(J) -> float:
    """Determinant of a 3x3 matrix given as rows (cheaper than numpy's LU for one matrix)."""
    (a, b, c), (d, e, f), (g, h, i) = J
    return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)


def _solve3(J, det: float, y) -> np.ndarray:
    """``J^-1 y`` by Cramer's rule, ``J`` as rows of floats with determinant ``det``."""
    (a, b, c), (d, e, f), (g, h, i) = J
    u, v, w = y
    return np.array([u * (e * i - f * h) - b * (v * i - f * w) + c * (v * h - e * w),
                     a * (v * i - f * w) - u * (d * i - f * g) + c * (d * w - v * g),
                     a * (e * w - v * h) - b * (d * w - v * g) + u * (d * h - e * g)]) / det


_POSITION_GAINS = np.array([g[0] for g in hand.FINGER_GAINS])
"""Position-loop stiffness of the abduction, proximal and middle actuators, N·m/rad."""
_POSITION_COMPLIANCE = [1.0 / g for g in _POSITION_GAINS.tolist()]


def position_compliance(q, strength: float = 1.0) -> np.ndarray:
    """Cartesian compliance ``J K_p^-1 J^T`` (m/N, 3x3) of a finger's position loop at ``q``.

    ``strength`` scales the actuator stiffness (the thumb's ``hand.THUMB_STRENGTH``).
    """
    J = FINGER.jacobian(q)
    return (J / (_POSITION_GAINS * strength)) @ J.T


def _compliance_along(q, d: np.ndarray, strength: float) -> float:
    """``d^T C_q d`` (m/N) of :func:`position_compliance`, on floats."""
    (r0, r1, r2), (d0, d1, d2) = FINGER.jacobian_rows(q), d.tolist()
    return sum((d0 * a + d1 * b + d2 * c) ** 2 * k
               for a, b, c, k in zip(r0, r1, r2, _POSITION_COMPLIANCE)) / strength


def _path_point(state: FingerState) -> np.ndarray:
    """Reference point at arc length ``sigma`` on p0 -> p1 -> p2.

    With ``joint_leg`` the first leg is the fingertip's path under a linear joint motion from
    ``q0`` to ``q1`` (parametrised by the straight leg's length), which never leaves the
    workspace as a straight line between two reachable points can."""
    p1 = state.p1.tolist()
    first = math.dist(p1, state.p0.tolist())
    if state.sigma < first and first > 0:
        if state.joint_leg:
            return FINGER.forward(state.q0 + (state.sigma / first) * (state.q1 - state.q0))
        return state.p0 + state.sigma * ((state.p1 - state.p0) / first)
    second = math.dist(state.p2.tolist(), p1)
    if second > 0:
        return state.p1 + min(state.sigma - first, second) * ((state.p2 - state.p1) / second)
    return state.p1.copy()


def _set_path(state: FingerState, start, via, end) -> None:
    state.p0, state.p1, state.p2 = (np.array(p, dtype=float) for p in (start, via, end))
    state.joint_leg = 0.0
    p1 = state.p1.tolist()
    state.length = math.dist(p1, state.p0.tolist()) + math.dist(state.p2.tolist(), p1)
    state.sigma = 0.0


def _reach_path(state: FingerState, cmd: FingerCommand, start, impedance_only: bool) -> None:
    """Path from ``start`` to the line start (skipped if ``start`` is already on the line ahead
    of it) and on through the expected contact (plus the overtravel unless impedance-only)."""
    I_c, E_c = cmd.tip_line
    end = E_c if impedance_only else E_c + cmd.overtravel * cmd.d
    along = float(np.dot(start - I_c, cmd.d))
    off_line = np.linalg.norm(start - I_c - along * cmd.d)
    via = start if (off_line < 5e-4 and along >= 0.0) else I_c
    _set_path(state, start, via, end)
    if via is I_c:
        try:
            state.q0, state.q1 = FINGER.inverse(start), FINGER.inverse(I_c)
            state.joint_leg = 1.0
        except UnreachableError:
            pass  # the straight leg; the finger misses if it leaves the workspace


def _enter(state: FingerState, cmd: FingerCommand, x_now: np.ndarray, impedance_only: bool) -> None:
    """Entry actions of ``cmd.mode`` (a new mode or a new approach line)."""
    state.mode = float(MODES.index(cmd.mode))
    state.line = np.concatenate([cmd.E, cmd.d])
    state.on_count = state.off_count = 0.0
    if cmd.mode == "grasp" and state.s == GRASP:
        return  # a new line while grasping: keep the grasp, its anchor and its transient
    state.e = np.zeros(3)
    state.e_dot = np.zeros(3)
    if cmd.mode == "idle":
        _set_path(state, x_now, x_now, x_now)
    elif cmd.mode == "reach":
        state.s = FREE
        _reach_path(state, cmd, x_now, impedance_only)
    elif cmd.mode == "retract":
        state.s = FREE
        target = cmd.tip_line[0]
        _set_path(state, x_now, target, target)
        try:
            state.q0, state.q1 = FINGER.inverse(x_now), FINGER.inverse(target)
            state.joint_leg = 1.0
        except UnreachableError:
            pass  # straight back
    elif cmd.mode == "grasp" and state.s not in (CONTACT, GRASP) and not impedance_only:
        # No contact to grasp from: approach as in reach; the grasp starts on touch.
        state.s = FREE
        _reach_path(state, cmd, x_now, impedance_only)


def _start_grasp(state: FingerState, cmd: FingerCommand, anchor: np.ndarray, q, force: float,
                 gains: ControlGains, strength: float) -> None:
    """Enter s = 2. ``anchor`` is the fingertip centre where it presses with ``force`` (N) now
    (or the planned one, at no force, without a touch); the target is where the position loop's
    stiffness and the skin make the grasp force: ``C_q F_g`` of position-loop deflection and the
    skin's extra penetration ``δ(F_g) - δ(F)`` further along d. The commanded point moves there
    from where it is, without a step."""
    state.s = GRASP
    C_q = _compliance_along(q, cmd.d, strength)
    offset = (C_q * cmd.grasp_force + gains.skin_penetration(cmd.grasp_force)
              - gains.skin_penetration(force))
    state.x_touch = np.asarray(anchor, dtype=float) + offset * cmd.d
    state.e = state.x_c - state.x_touch
    state.e_dot = np.zeros(3)


def _impedance(state: FingerState, x_d: np.ndarray, F_ext: np.ndarray, gains: ControlGains,
               h: float) -> np.ndarray:
    """Advance ``M ë + B ė + K e = F_ext`` one step (semi-implicit Euler); return ``x_d + e``.

    On floats, in numpy's order of operations."""
    K, B, M = gains.stiffness, gains.damping, gains.mass
    e_dot = [v + h * ((f - B * v - K * e) / M)
             for f, v, e in zip(F_ext.tolist(), state.e_dot.tolist(), state.e.tolist())]
    e = [e + h * v for e, v in zip(state.e.tolist(), e_dot)]
    state.e_dot, state.e = np.array(e_dot), np.array(e)
    return x_d + state.e


def step(state: FingerState, cmd: FingerCommand, q_measured, normal_force: float,
         gains: ControlGains, h: float, *, strength: float = 1.0,
         impedance_only: bool = False, in_place: bool = False) -> FingerState:
    """One controller period ``h`` (s) of one finger: the new state from the old, the command,
    the measured joint angles ``q_measured`` (rad, 3) and the measured normal force (N).

    ``in_place`` updates and returns ``state`` itself (for a caller that owns it, such as a
    freshly unpacked one) instead of a copy. Never raises for an unreachable target: the finger
    holds its last reachable point and ``s`` becomes -1.
    """
    if not in_place:
        state = state.copy()
    q_measured = np.asarray(q_measured, dtype=float)
    F_n = max(float(normal_force), 0.0)
    first = state.mode < 0
    line_changed = max(abs(a - b) for a, b in zip(state.line.tolist(),
                                                  cmd.E.tolist() + cmd.d.tolist())) > 1e-9
    entering = first or MODES.index(cmd.mode) != int(state.mode) or (
        line_changed and cmd.mode in ("reach", "retract", "grasp"))
    if not entering and cmd.mode == "idle" and state.s != CONTACT:
        state.xdot_c = np.zeros(3)  # holding: joint targets unchanged (the cheap common case)
        state.v_c = np.zeros(3)
        return state
    x_now = FINGER.forward(q_measured)
    if first:
        state.x_c = x_now
        state.q_c = q_measured.copy()
    if entering:
        _enter(state, cmd, state.x_c, impedance_only)
        if cmd.mode == "grasp" and (state.s == CONTACT or impedance_only):
            touching = state.s == CONTACT
            _start_grasp(state, cmd, x_now if touching else cmd.tip_line[1], q_measured,
                         F_n if touching else 0.0, gains, strength)

    d = cmd.d
    F_on = gains.touch_threshold(cmd.contact_force)
    F_off = gains.release_threshold(cmd.contact_force)
    x_prev = state.x_c.copy()
    approaching = cmd.mode in ("reach", "grasp") and state.s in (FREE, MISSED)

    if approaching and state.s == MISSED:
        # A missed finger that is then touched (the object came to it) is in contact after all.
        x_c = state.x_c
        state.on_count = state.on_count + 1 if F_n >= F_on else 0.0
        if not impedance_only and state.on_count >= gains.debounce:
            state.s = CONTACT
            state.x_touch = np.asarray(x_now, dtype=float).copy()
            x_c = state.x_touch
            state.xi = 0.0
            state.off_count = 0.0
    elif approaching:
        if impedance_only:
            state.sigma = min(state.sigma + cmd.speed_at(state) * h, state.length)
        else:
            state.on_count = state.on_count + 1 if F_n >= F_on else 0.0
            if state.on_count == 0:
                state.sigma = min(state.sigma + cmd.speed_at(state) * h, state.length)
        x_d = _path_point(state)
        x_c = _impedance(state, x_d, -F_n * d, gains, h)
        if not impedance_only and state.on_count >= gains.debounce:
            state.s = CONTACT
            state.x_touch = x_c.copy()
            state.xi = 0.0
            state.off_count = 0.0
            if cmd.mode == "grasp":
                state.x_c = x_c
                _start_grasp(state, cmd, x_now, q_measured, F_n, gains, strength)
                x_c = state.x_c
        elif not impedance_only and state.sigma >= state.length and state.on_count == 0:
            state.s = MISSED
    elif cmd.mode in ("reach", "idle") and state.s == CONTACT:
        state.off_count = state.off_count + 1 if F_n < F_off else 0.0
        if state.off_count >= gains.lost_samples and cmd.mode == "reach":
            state.s = FREE
            _reach_path(state, cmd, state.x_c, impedance_only)
            state.e = np.zeros(3)
            state.e_dot = np.zeros(3)
            x_c = state.x_c
        else:
            C_d = (_compliance_along(q_measured, d, strength)
                   + gains.contact_compliance(cmd.contact_force))
            e_f = cmd.contact_force - F_n
            state.xi += C_d * gains.force_ki * e_f * h
            x_c = state.x_touch + (C_d * gains.force_kp * e_f + state.xi) * d
    elif cmd.mode == "grasp":  # s == GRASP: the impedance of the position loop itself
        omega = 6.0 / gains.grasp_time
        e_ddot = -2.0 * omega * state.e_dot - omega * omega * state.e
        state.e_dot = state.e_dot + h * e_ddot
        state.e = state.e + h * state.e_dot
        x_c = state.x_touch + state.e
    elif cmd.mode == "retract":
        state.sigma = min(state.sigma + cmd.speed_at(state) * h, state.length)
        x_c = _path_point(state)
    else:  # idle when free, grasped or missed: hold the commanded point
        x_c = state.x_c

    try:
        q_c = FINGER.inverse(x_c)
    except UnreachableError:
        # Out of reach: missed, unless the finger is pressing something (then the debounce
        # above turns it into a contact at the next samples).
        if cmd.mode in ("reach", "grasp") and not impedance_only and F_n < F_on:
            state.s = MISSED
        state.xdot_c = np.zeros(3)
        state.v_c = np.zeros(3)
        return state
    state.x_c = np.asarray(x_c, dtype=float)
    state.xdot_c = (state.x_c - x_prev) / h
    state.q_c = q_c
    J = FINGER.jacobian_rows(q_c)
    det = _det3(J)
    if abs(det) > 1e-9:
        state.v_c = _solve3(J, det, state.xdot_c.tolist())
    else:  # a stretched finger: the least-squares joint velocity
        state.v_c = np.linalg.lstsq(np.array(J), state.xdot_c, rcond=1e-6)[0]
    return state


def default_contact_force(obj, contact_height: float, push_direction, *,
                          fraction: float = 1.0 / 3.0, minimum: float = 0.05,
                          gravity: float = _STANDARD_GRAVITY) -> float:
    """Default contact force F_c (N) for one finger touching ``obj`` (an ``ObjectModel``).

    ``fraction`` (1/3) of the smaller of the sliding limit ``μ_table m g`` and the tipping limit
    ``m g a / h``, ``a`` the distance from the centre of mass to the far footprint edge along the
    push's horizontal part (the footprint half-width, so ``m g a / h = m g w / (2h)`` for a
    footprint of width ``w``) and ``h = contact_height`` (m above the object's bottom).
    ``push_direction`` is in the object frame O (or any frame with a vertical z). A sphere's
    footprint is a point (no tipping margin at all), so the result never falls below ``minimum``
    (0.05 N, the tactile on-threshold). Raises ValueError for a height outside the object or a
    push direction without a horizontal part.
    """
    h = float(contact_height)
    if not math.isfinite(h) or not 0.0 < h <= obj.height:
        raise ValueError(f"contact_height must be in (0, {obj.height}] m, got {contact_height!r}")
    u = np.asarray(push_direction, dtype=float).reshape(-1)
    if u.shape != (3,) or not np.all(np.isfinite(u)) or np.linalg.norm(u[:2]) < 1e-9:
        raise ValueError(f"push_direction must be 3 finite numbers with a horizontal part, "
                         f"got {push_direction!r}")
    u = u[:2] / np.linalg.norm(u[:2])
    weight = obj.mass * gravity
    footprint = obj.cross_section(0.0)
    com = np.asarray(obj.p_OCm, dtype=float)[:2]
    if hasattr(footprint, "radius"):
        a = float(footprint.radius)
    else:
        a = float(np.max((np.asarray(footprint.vertices) - com) @ u))
    sliding = obj.friction_table * weight
    tipping = weight * max(a, 0.0) / h
    return max(fraction * min(sliding, tipping), minimum)
