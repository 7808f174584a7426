"""A frozen copy of the finger controller's and the tactile sensor's hot path as they were before
issue 17's speed-up (commit 48cb67c), for ``bench_controller.py`` to time side by side with the
current code and for ``tests/test_finger_control_equivalence.py`` to compare against.

Not used by the package. Only the code that ran every step is here; the commands, gains and the
sensor's construction are the package's own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import BasicVector, Context, DiscreteValues

from adagrasp_drake.control.finger_control import (CONTACT, FREE, GRASP, MISSED, MODES,
                                                   ControlGains, FingerCommand)
from adagrasp_drake.control.finger_control import FingerState as _NewFingerState
from adagrasp_drake.robot import hand
from adagrasp_drake.robot.finger_kinematics import FingerKinematics, UnreachableError
from adagrasp_drake.systems.tactile import (_PER_FINGER, _SLICES, TactileNoise, _Kinds,
                                             _skin_normal)


# --- finger_kinematics.FingerKinematics (forward, jacobian, inverse) ---
class _OldKinematics(FingerKinematics):
    """The package's kinematics with the old forward, jacobian and inverse."""

    def forward(self, q) -> np.ndarray:
        """Fingertip centre ``p_B`` (m) for joint angles ``q = (a, q1, q2)`` (rad)."""
        a, q1, q2 = _three(q, "q")
        u, w = self._plane(q1, q2)
        return np.array([u, -w * math.sin(a), w * math.cos(a)])

    def jacobian(self, q) -> np.ndarray:
        """3x3 ``∂p_B/∂q`` (m/rad), the distal coupling included (middle column = q2 + q3)."""
        a, q1, q2 = _three(q, "q")
        s1, c1 = math.sin(q1), math.cos(q1)
        s2, c2 = math.sin(q1 + q2), math.cos(q1 + q2)
        s3, c3 = math.sin(q1 + 2 * q2), math.cos(q1 + 2 * q2)
        l1, l2, l3 = self.l1, self.l2, self.l3
        w = l1 * c1 + l2 * c2 + l3 * c3
        du1 = w
        dw1 = -(l1 * s1 + l2 * s2 + l3 * s3)
        du2 = l2 * c2 + 2 * l3 * c3
        dw2 = -l2 * s2 - 2 * l3 * s3
        s, c = math.sin(a), math.cos(a)
        return np.array([
            [0.0, du1, du2],
            [-w * c, -dw1 * s, -dw2 * s],
            [-w * s, dw1 * c, dw2 * c],
        ])

    def inverse(self, p_B) -> np.ndarray:
        """Joint angles ``(a, q1, q2)`` (rad) that put the fingertip centre at ``p_B`` (m).

        Closed form. Raises :class:`UnreachableError` naming the violated limit when no
        solution lies within the joint limits; never clamps.
        """
        x, y, z = _three(p_B, "p_B")
        # Abduction: the flexion plane contains the x axis and the point; keep w on the side
        # that gives an abduction angle within ±90°.
        w = math.copysign(math.hypot(y, z), z if z != 0.0 else 1.0)
        a = math.atan2(-y, z) if z >= 0 else math.atan2(y, -z)
        r = math.hypot(x, w)
        q2 = self._middle_angle_for_reach(r)
        u0, w0 = self._plane(0.0, q2)
        q1 = math.remainder(math.atan2(x, w) - math.atan2(u0, w0), 2 * math.pi)
        q = np.array([a, q1, q2])
        names = ("abduction", "proximal", "middle")
        limits = (self.abduction_limits, self.proximal_limits, self.middle_limits)
        for value, (lo, hi), name in zip((a, q1, q2), limits, names):
            if not lo - 1e-9 <= value <= hi + 1e-9:
                raise UnreachableError(
                    f"fingertip target {np.round([x, y, z], 5).tolist()} m needs the {name} "
                    f"joint at {math.degrees(value):.2f} deg, outside [{math.degrees(lo):.1f}, "
                    f"{math.degrees(hi):.1f}] deg"
                )
        return np.clip(q, *_limit_arrays(self))  # only removes the 1e-9 rounding margin


@lru_cache(maxsize=None)
def _limit_arrays(kinematics: FingerKinematics) -> tuple[np.ndarray, np.ndarray]:
    return kinematics.lower, kinematics.upper


def _three(v, field: str) -> np.ndarray:
    if type(v) is np.ndarray and v.shape == (3,) and v.dtype == float:
        if not (math.isfinite(v[0]) and math.isfinite(v[1]) and math.isfinite(v[2])):
            raise ValueError(f"{field} must be 3 finite numbers, got {v!r}")
        return v
    arr = np.asarray(v, dtype=float).reshape(-1)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{field} must be 3 finite numbers, got {v!r}")
    return arr


FINGER = _OldKinematics()


# --- finger_control ---
class FingerState(_NewFingerState):
    """The fields of the package's state, with the old packing."""

    def pack(self) -> np.ndarray:
        out = np.empty(self.SIZE)
        i = 0
        for name, n in self._LAYOUT:
            out[i:i + n] = getattr(self, name)
            i += n
        return out

    def copy(self) -> FingerState:
        return FingerState(**{k: v.copy() if isinstance(v, np.ndarray) else v
                              for k, v in vars(self).items()})

    @classmethod
    def unpack(cls, x) -> FingerState:
        x = np.asarray(x, dtype=float)
        values, i = {}, 0
        for name, n in cls._LAYOUT:
            values[name] = float(x[i]) if n == 1 else x[i:i + n].copy()
            i += n
        return cls(**values)
def _speed_at(cmd: FingerCommand, state: FingerState) -> float:
    first = float(np.linalg.norm(state.p1 - state.p0))
    return cmd.lead_speed if state.sigma < first else cmd.speed


def _tip_line(cmd: FingerCommand) -> tuple[np.ndarray, np.ndarray]:
    shift = hand.FINGERTIP_RADIUS * cmd.d
    return cmd.I - shift, cmd.E - shift


def _det3(J: np.ndarray) -> float:
    """Determinant of a 3x3 matrix (cheaper than numpy's LU for one small matrix)."""
    return float(J[0, 0] * (J[1, 1] * J[2, 2] - J[1, 2] * J[2, 1])
                 - J[0, 1] * (J[1, 0] * J[2, 2] - J[1, 2] * J[2, 0])
                 + J[0, 2] * (J[1, 0] * J[2, 1] - J[1, 1] * J[2, 0]))


_POSITION_GAINS = np.array([g[0] for g in hand.FINGER_GAINS])
"""Position-loop stiffness of the abduction, proximal and middle actuators, N·m/rad."""


def position_compliance(q, strength: float = 1.0) -> np.ndarray:
    """Cartesian compliance ``J K_p^-1 J^T`` (m/N, 3x3) of a finger's position loop at ``q``.

    ``strength`` scales the actuator stiffness (the thumb's ``hand.THUMB_STRENGTH``).
    """
    J = FINGER.jacobian(q)
    return (J / (_POSITION_GAINS * strength)) @ J.T


def _path_point(state: FingerState) -> tuple[np.ndarray, np.ndarray]:
    """Reference point at arc length ``sigma`` on p0 -> p1 -> p2 and the unit tangent there.

    With ``joint_leg`` the first leg is the fingertip's path under a linear joint motion from
    ``q0`` to ``q1`` (parametrised by the straight leg's length), which never leaves the
    workspace as a straight line between two reachable points can."""
    first = np.linalg.norm(state.p1 - state.p0)
    if state.sigma < first and first > 0:
        u = (state.p1 - state.p0) / first
        if state.joint_leg:
            return FINGER.forward(state.q0 + (state.sigma / first) * (state.q1 - state.q0)), u
        return state.p0 + state.sigma * u, u
    second = np.linalg.norm(state.p2 - state.p1)
    u = (state.p2 - state.p1) / second if second > 0 else np.zeros(3)
    return state.p1 + min(state.sigma - first, second) * u, u


def _set_path(state: FingerState, start, via, end) -> None:
    state.p0, state.p1, state.p2 = (np.array(p, dtype=float) for p in (start, via, end))
    state.joint_leg = 0.0
    state.length = float(np.linalg.norm(state.p1 - state.p0) + np.linalg.norm(state.p2 - state.p1))
    state.sigma = 0.0


def _reach_path(state: FingerState, cmd: FingerCommand, start, impedance_only: bool) -> None:
    """Path from ``start`` to the line start (skipped if ``start`` is already on the line ahead
    of it) and on through the expected contact (plus the overtravel unless impedance-only)."""
    I_c, E_c = _tip_line(cmd)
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
        target = _tip_line(cmd)[0]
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
    C_q = float(cmd.d @ position_compliance(q, strength) @ cmd.d)
    offset = (C_q * cmd.grasp_force + gains.skin_penetration(cmd.grasp_force)
              - gains.skin_penetration(force))
    state.x_touch = np.asarray(anchor, dtype=float) + offset * cmd.d
    state.e = state.x_c - state.x_touch
    state.e_dot = np.zeros(3)


def _impedance(state: FingerState, x_d: np.ndarray, F_ext: np.ndarray, gains: ControlGains,
               h: float) -> np.ndarray:
    """Advance ``M ë + B ė + K e = F_ext`` one step (semi-implicit Euler); return ``x_d + e``."""
    e_ddot = (F_ext - gains.damping * state.e_dot - gains.stiffness * state.e) / gains.mass
    state.e_dot = state.e_dot + h * e_ddot
    state.e = state.e + h * state.e_dot
    return x_d + state.e


def step(state: FingerState, cmd: FingerCommand, q_measured, normal_force: float,
         gains: ControlGains, h: float, *, strength: float = 1.0,
         impedance_only: bool = False) -> FingerState:
    """One controller period ``h`` (s) of one finger: the new state from the old, the command,
    the measured joint angles ``q_measured`` (rad, 3) and the measured normal force (N).

    Never raises for an unreachable target: the finger holds its last reachable point and ``s``
    becomes -1.
    """
    state = state.copy()
    q_measured = np.asarray(q_measured, dtype=float)
    F_n = max(float(normal_force), 0.0)
    first = state.mode < 0
    line_changed = (np.max(np.abs(state.line[:3] - cmd.E)) > 1e-9
                    or np.max(np.abs(state.line[3:] - cmd.d)) > 1e-9)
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
            _start_grasp(state, cmd, x_now if touching else _tip_line(cmd)[1], q_measured,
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
            state.sigma = min(state.sigma + _speed_at(cmd, state) * h, state.length)
        else:
            state.on_count = state.on_count + 1 if F_n >= F_on else 0.0
            if state.on_count == 0:
                state.sigma = min(state.sigma + _speed_at(cmd, state) * h, state.length)
        x_d, _ = _path_point(state)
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
            C_d = (float(d @ position_compliance(q_measured, strength) @ d)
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
        state.sigma = min(state.sigma + _speed_at(cmd, state) * h, state.length)
        x_c, _ = _path_point(state)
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
    J = FINGER.jacobian(q_c)
    if abs(_det3(J)) > 1e-9:
        state.v_c = np.linalg.solve(J, state.xdot_c)
    else:  # a stretched finger: the least-squares joint velocity
        state.v_c = np.linalg.lstsq(J, state.xdot_c, rcond=1e-6)[0]
    return state


# --- the controller's update (systems/finger_controller.py) ---
class ControllerUpdate:
    """The old ``HybridFingerController`` methods that ran every step, mixed into a subclass of
    the current system."""

    def finger_states(self, context: Context) -> list[FingerState]:
        """The five fingers' controller states in ``context`` (this system's)."""
        x = context.get_discrete_state(self._xd).get_value()
        n = FingerState.SIZE
        return [FingerState.unpack(x[i * n:(i + 1) * n]) for i in range(len(hand.FINGERS))]

    def _update(self, context: Context, discrete_state: DiscreteValues) -> None:
        q = self._state_port.Eval(context)[:self._nq]
        forces = self._force_port.Eval(context)
        command = self._command_port.Eval(context)
        new = [step(state, command[f], q[self._q_index[i]], forces[i], self._gains, self._period,
                    strength=self._strength[i], impedance_only=self._impedance_only).pack()
               for i, (f, state) in enumerate(zip(hand.FINGERS, self.finger_states(context)))]
        discrete_state.get_mutable_vector(self._xd).SetFromVector(np.concatenate(new))

    def _calc_s(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector([s.s for s in self.finger_states(context)])

    def _calc_x(self, context: Context, output: BasicVector) -> None:
        q = self._state_port.Eval(context)[:self._nq]
        output.SetFromVector(np.concatenate([
            FINGER.forward(q[self._q_index[i]]) if s.mode < 0 else s.x_c
            for i, s in enumerate(self.finger_states(context))]))


# --- tactile.measure ---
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


def measure(contact_results: ContactResults, X_WF: list[RigidTransform], kinds: _Kinds,
            noise: TactileNoise, rng: np.random.Generator | None,
            on_threshold: float) -> np.ndarray:
    """The sensor's measurement vector from one ``ContactResults`` (layout: ``FINGER_FIELDS``
    per finger, then the object's force from non-fingertip hand bodies, N). ``rng`` draws the
    noise; None when ``noise`` is zero (making a generator costs more than a noise-free
    reading)."""
    n_fingers = len(X_WF)
    R_WF = [X.rotation().matrix() for X in X_WF]
    p_WF = [X.translation() for X in X_WF]
    touches = [_Touch.empty() for _ in range(n_fingers)]
    other = np.zeros(n_fingers)
    hand_on_object = 0.0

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
            t = touches[finger_a]
            t.force += force_on_a
            t.vector_area += weight * normal_into_a
            t.weighted_point += weight * point
            t.weight += weight
        elif kind_a == "tip":
            other[finger_a] += np.linalg.norm(force_on_a)
        elif kind_a == "hand" and kind_b == "object":
            hand_on_object += np.linalg.norm(force_on_a)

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
            into_object = _skin_normal(R_WF[finger], p_WF[finger], kinds.spine_F[finger],
                                       centroid)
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
    for i, touch in enumerate(touches):
        row = out[i * _PER_FINGER:(i + 1) * _PER_FINGER]
        noisy_other = other[i] + (rng.normal(0.0, noise.force_sigma) if noise.force_sigma else 0.0)
        row[_SLICES["other_force"]] = max(noisy_other, 0.0)
        if touch.weight == 0.0:
            continue
        R_FW = R_WF[i].T
        n_W = touch.vector_area / np.linalg.norm(touch.vector_area)
        n_F = R_FW @ n_W
        p_F = R_FW @ (touch.weighted_point / touch.weight - p_WF[i])
        if noise.location_sigma:
            step = rng.normal(0.0, noise.location_sigma, 3)
            p_F = p_F + step - np.dot(step, n_F) * n_F  # a skin errs along itself
        f_F = R_FW @ touch.force
        normal_force = float(np.dot(touch.force, n_W))
        total_force = float(np.linalg.norm(touch.force))
        if noise.force_sigma:
            f_F = f_F + rng.normal(0.0, noise.force_sigma, 3)
            normal_force += rng.normal(0.0, noise.force_sigma)
            total_force = max(total_force + rng.normal(0.0, noise.force_sigma), 0.0)
        row[_SLICES["in_contact"]] = 1.0 if normal_force >= on_threshold else 0.0
        row[_SLICES["p_FC"]] = p_F
        row[_SLICES["n_F"]] = n_F
        row[_SLICES["f_F"]] = f_F
        row[_SLICES["normal_force"]] = normal_force
        row[_SLICES["total_force"]] = total_force
    out[-1] = hand_on_object
    return out
