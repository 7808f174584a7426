"""HybridFingerController: impedance/force control of all five fingers in one LeafSystem.

One system for the whole hand (a Python system costs about 60-130 µs an update, five would cost five
times that). The control laws and the state function are in
:mod:`adagrasp_drake.control.finger_control`; this system only packs one
:class:`~adagrasp_drake.control.finger_control.FingerState` per finger into its discrete state,
updates it by a periodic event at the controller rate and reads it out.

Cost (``benchmarks/bench_controller.py`` on this 2-core machine, under load): an update of the
five fingers about 0.5 ms when they reach or press (kinematics and the 3x3 solve in Python, on
floats) and 0.2 ms when they idle, 0.4 times the cost before issue 17; at the default 2 ms period
that is below the plant's own cost.

Commands are given in each finger's base frame B (``{finger}_base``); the supervisor converts from
the object frame with ``X_PB = hand.FINGER_BASES[finger]`` and the palm pose.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

from adagrasp_drake.robot import hand
from adagrasp_drake.control.finger_control import ControlGains, FingerState, step
from adagrasp_drake.control.messages import HandCommand
from adagrasp_drake.robot.finger_kinematics import FINGER
from adagrasp_drake.robot.joints import actuated_joint_names

PERIOD = 0.002
"""The controller's default period, s."""


class HybridFingerController(LeafSystem):
    """The hybrid impedance/force controller of the five fingers (see the module docstring).

    Inputs: ``hand_state`` (the plant's ``get_state_output_port(hand)``), ``normal_force`` (5, N,
    the TactileSensor's), ``command`` (abstract,
    :class:`~adagrasp_drake.control.messages.HandCommand`). Outputs:
    ``desired_state`` (30 = [q_d; v_d] in the order of the hand's actuators, for
    ``plant.get_desired_state_input_port(hand)``), ``state_function`` (5: 0 free, 1 contact,
    2 grasp, -1 missed), ``p_BC_commanded`` (15, m, each finger's commanded fingertip centre in
    its base frame) and ``tracking_error`` (5, m: how far each measured fingertip centre is from
    the commanded one; 0 before the first update). A finger that lags its command by millimetres
    without a touch is held back: stuck, or pressing with a dead sensor. ``period`` (s) is the
    controller rate; ``impedance_only`` the baseline strategy without state-function switching.
    Before the first update the desired state and the commanded fingertip are the measured ones.
    The TactileSensor must measure the five fingers in ``hand.FINGERS`` order. Raises ValueError
    for a period outside (0, 0.02] s.
    """

    def __init__(self, plant: MultibodyPlant, hand_model, *, period: float = PERIOD,
                 gains: ControlGains = ControlGains(), impedance_only: bool = False):
        super().__init__()
        if not np.isfinite(period) or not 0 < period <= 0.02:
            raise ValueError(f"controller period must be in (0, 0.02] s, got {period!r}")
        self._period = float(period)
        self._gains = gains
        self._impedance_only = bool(impedance_only)
        nq = plant.num_positions(hand_model)
        self._nq = nq
        position_index = plant.GetPositionsFromArray(
            hand_model, np.arange(plant.num_positions(), dtype=float)).astype(int)
        position_index = list(position_index)
        actuated = actuated_joint_names(plant, hand_model)
        self._q_index = []   # per finger: 3 indices into the hand's positions (an array)
        self._out_index = []  # per finger: 3 indices into the desired state's q part
        for f in hand.FINGERS:
            joints = hand.FingerNames(f).actuated_joints
            self._q_index.append(np.array([position_index.index(
                plant.GetJointByName(j, hand_model).position_start()) for j in joints]))
            self._out_index.append([actuated.index(j) for j in joints])
        self._n_actuated = len(actuated)
        # Where each finger's mode, q_c and v_c sit in the packed discrete state (the desired
        # state is read from there at every plant step, so without unpacking).
        n, offsets = FingerState.SIZE, FingerState.offsets()
        self._mode_at = np.repeat([i * n + offsets["mode"] for i in range(len(hand.FINGERS))], 3)
        self._qc_at = np.concatenate([i * n + offsets["q_c"] + np.arange(3)
                                      for i in range(len(hand.FINGERS))])
        self._vc_at = np.concatenate([i * n + offsets["v_c"] + np.arange(3)
                                      for i in range(len(hand.FINGERS))])
        self._s_at = np.array([i * n + offsets["s"] for i in range(len(hand.FINGERS))])
        self._xc_at = np.concatenate([i * n + offsets["x_c"] + np.arange(3)
                                      for i in range(len(hand.FINGERS))])
        self._q_from = np.concatenate(self._q_index)
        self._q_to = np.concatenate(self._out_index)
        self._strength = [hand.THUMB_STRENGTH if f == "thumb" else 1.0 for f in hand.FINGERS]

        self._state_port = self.DeclareVectorInputPort("hand_state", 2 * nq)
        self._force_port = self.DeclareVectorInputPort("normal_force", len(hand.FINGERS))
        self._command_port = self.DeclareAbstractInputPort(
            "command", AbstractValue.Make(HandCommand()))
        self._xd = self.DeclareDiscreteState(np.tile(FingerState().pack(), len(hand.FINGERS)))
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        self.DeclareVectorOutputPort("desired_state", 2 * self._n_actuated, self._calc_desired,
                                     prerequisites_of_calc={self.xd_ticket(),
                                                            self.input_port_ticket(
                                                                self._state_port.get_index())})
        self.DeclareVectorOutputPort("state_function", len(hand.FINGERS), self._calc_s,
                                     prerequisites_of_calc={self.xd_ticket()})
        self.DeclareVectorOutputPort("p_BC_commanded", 3 * len(hand.FINGERS), self._calc_x,
                                     prerequisites_of_calc={self.xd_ticket(),
                                                            self.input_port_ticket(
                                                                self._state_port.get_index())})
        self.DeclareVectorOutputPort("tracking_error", len(hand.FINGERS), self._calc_lag,
                                     prerequisites_of_calc={self.xd_ticket(),
                                                            self.input_port_ticket(
                                                                self._state_port.get_index())})

    @property
    def period(self) -> float:
        return self._period

    @property
    def gains(self) -> ControlGains:
        return self._gains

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
                    strength=self._strength[i], impedance_only=self._impedance_only,
                    in_place=True).pack()
               for i, (f, state) in enumerate(zip(hand.FINGERS, self.finger_states(context)))]
        discrete_state.get_mutable_vector(self._xd).SetFromVector(np.concatenate(new))

    def _calc_desired(self, context: Context, output: BasicVector) -> None:
        x = context.get_discrete_state(self._xd).get_value()
        started = x[self._mode_at] >= 0
        out = np.zeros(2 * self._n_actuated)
        if not started.all():
            q = self._state_port.Eval(context)[:self._nq]
            out[self._q_to] = q[self._q_from]
        out[self._q_to[started]] = x[self._qc_at[started]]
        out[self._n_actuated + self._q_to[started]] = x[self._vc_at[started]]
        output.SetFromVector(out)

    def _calc_s(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(context.get_discrete_state(self._xd).get_value()[self._s_at])

    def _calc_x(self, context: Context, output: BasicVector) -> None:
        x = context.get_discrete_state(self._xd).get_value()
        out = x[self._xc_at]
        if (x[self._mode_at] < 0).any():
            q = self._state_port.Eval(context)[:self._nq]
            for i, index in enumerate(self._q_index):
                if x[self._mode_at[3 * i]] < 0:
                    out[3 * i:3 * i + 3] = FINGER.forward(q[index])
        output.SetFromVector(out)

    def _calc_lag(self, context: Context, output: BasicVector) -> None:
        x = context.get_discrete_state(self._xd).get_value()
        q = self._state_port.Eval(context)[:self._nq]
        lag = np.zeros(len(hand.FINGERS))
        for i, index in enumerate(self._q_index):
            if x[self._mode_at[3 * i]] >= 0:
                lag[i] = np.linalg.norm(FINGER.forward(q[index]) - x[self._xc_at[3 * i:3 * i + 3]])
        output.SetFromVector(lag)


def connect_finger_controller(builder, plant: MultibodyPlant, hand_model, controller,
                              tactile_sensor, desired_state_input=None) -> None:
    """Wire the plant's hand state, the sensor's normal forces and the desired-state output (into
    ``desired_state_input``, by default the plant's desired-state input of the hand).

    Raises ValueError if ``tactile_sensor`` does not measure the five fingers in ``hand.FINGERS``
    order (the controller reads its ``normal_force`` by that order).
    """
    if tuple(tactile_sensor.fingers) != tuple(hand.FINGERS):
        raise ValueError(f"tactile sensor fingers must be {hand.FINGERS}, got "
                         f"{tactile_sensor.fingers}")
    builder.Connect(plant.get_state_output_port(hand_model), controller.GetInputPort("hand_state"))
    builder.Connect(tactile_sensor.GetOutputPort("normal_force"),
                    controller.GetInputPort("normal_force"))
    if desired_state_input is None:
        desired_state_input = plant.get_desired_state_input_port(hand_model)
    builder.Connect(controller.GetOutputPort("desired_state"), desired_state_input)
