"""ContactPoseEstimator: latch the pre-grasp contacts on request and fit the object pose error.

The supervisor raises ``request``, an :class:`~adagrasp_drake.control.messages.EstimateRequest`
(an id counting the requests, the components to fit, and ``c``, the error the arm has already
compensated, so that the fit starts from, and the position stage holds the angle of, the pose the
strategy now believes in). At its next periodic update the estimator takes the touching
fingertips' contacts through the measured joint angles
(:mod:`adagrasp_drake.sensing.contact_kinematics`): a fingertip touches if its skin reported
the touch within :data:`TOUCH_HOLD` before, and its contact is its last reported one. It fits
the pose error relative to ``X_WO_nominal · T(c)``
(:func:`adagrasp_drake.sensing.estimation.estimate_pose_error`), and holds
the result, expressed again relative to the nominal pose (``c`` then the fit), until the next
request. When the contacts cannot determine the pose (none at all, if fingers swept their
paths without a touch), the refused estimate carries the search pose
(:func:`adagrasp_drake.sensing.search.search_pose`, from the contacts and the request's swept
paths, relative to the nominal pose too) for the supervisor to look from next.
Only joint and tactile measurements enter; the object's true pose is never an input.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, Context, LeafSystem, State

from adagrasp_drake.control.messages import NO_ESTIMATE, EstimateRequest
from adagrasp_drake.sensing.contact_kinematics import (
    RobotKinematics,
    TouchReading,
    world_contacts,
)
from adagrasp_drake.sensing.estimation import Contact, PoseErrorEstimate, estimate_pose_error
from adagrasp_drake.sensing.search import search_pose
from adagrasp_drake.objects import ObjectModel


@dataclass(frozen=True)
class Latched:
    """What the estimator holds: the request it answered, its contacts and its estimate."""

    request_id: int = 0
    contacts: tuple[Contact, ...] = ()
    estimate: PoseErrorEstimate = NO_ESTIMATE

    def __deepcopy__(self, memo) -> Latched:
        return self  # immutable: Drake's state copies need not duplicate it


@dataclass(frozen=True)
class RecentTouches:
    """Per finger, its last reported touch (:class:`TouchReading`) or None (never yet)."""

    readings: tuple

    def __deepcopy__(self, memo) -> RecentTouches:
        return self  # immutable: Drake's state copies need not duplicate it


TOUCH_HOLD = 0.1
"""A fingertip counts as touching at the latch if its skin reported the touch within this time
(s) before it. A light touch near the threshold reads above it in one sample and below in the
next (the force noise), and the finger controller keeps a touch through 0.1 s of silence too
(``ControlGains.lost_samples``)."""

NOISE_STREAM = 2
"""Key of the encoder noise's random stream (with the seed and the request number)."""


@dataclass(frozen=True)
class EncoderNoise:
    """Gaussian joint-encoder noise (rad) for the kinematics of the contact points, seeded."""

    sigma: float = 0.0
    seed: int = 0

    def __post_init__(self):
        if not np.isfinite(self.sigma) or self.sigma < 0:
            raise ValueError(f"encoder noise sigma must be a finite number >= 0 rad, got "
                             f"{self.sigma!r}")


class ContactPoseEstimator(LeafSystem):
    """Pose-error estimator (see the module docstring).

    Inputs: ``arm_state``, ``hand_state`` (the plant's per-instance state outputs, [q; v]),
    ``in_contact``, ``p_FC``, ``n_F`` (the TactileSensor's outputs), ``request`` (abstract
    ``EstimateRequest``). Outputs: ``estimate`` (abstract ``PoseErrorEstimate``, ``NO_ESTIMATE``
    before the first answer), ``pose_error`` (5: dx m,
    dy m, dθ rad, valid 0/1, residual RMS m), ``served_request`` (1: the id answered).
    """

    def __init__(self, plant: MultibodyPlant, arm, hand_model, obj: ObjectModel,
                 X_WO_nominal: RigidTransform, *, fingers=None, period: float = 0.01,
                 encoder_noise: EncoderNoise = EncoderNoise()):
        super().__init__()
        if not np.isfinite(period) or period <= 0:
            raise ValueError(f"estimator period must be > 0 s, got {period!r}")
        kwargs = {} if fingers is None else {"fingers": fingers}
        self._kinematics = RobotKinematics(plant, arm, hand_model, **kwargs)
        self._object = obj
        self._X_WO_nominal = X_WO_nominal
        self._noise = encoder_noise
        n_fingers = len(self._kinematics.fingers)
        n_arm = plant.num_multibody_states(arm)
        n_hand = plant.num_multibody_states(hand_model)
        self._arm_port = self.DeclareVectorInputPort("arm_state", n_arm)
        self._hand_port = self.DeclareVectorInputPort("hand_state", n_hand)
        self._in_contact_port = self.DeclareVectorInputPort("in_contact", n_fingers)
        self._p_port = self.DeclareVectorInputPort("p_FC", 3 * n_fingers)
        self._n_port = self.DeclareVectorInputPort("n_F", 3 * n_fingers)
        self._request_port = self.DeclareAbstractInputPort(
            "request", AbstractValue.Make(EstimateRequest()))
        self._latched = self.DeclareAbstractState(AbstractValue.Make(Latched()))
        self._recent = self.DeclareAbstractState(
            AbstractValue.Make(RecentTouches((None,) * n_fingers)))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        self.DeclareAbstractOutputPort(
            "estimate", lambda: AbstractValue.Make(NO_ESTIMATE), self._calc_estimate,
            prerequisites_of_calc={self.abstract_state_ticket(self._latched)})
        self.DeclareVectorOutputPort(
            "pose_error", 5, self._calc_pose_error,
            prerequisites_of_calc={self.abstract_state_ticket(self._latched)})
        self.DeclareVectorOutputPort(
            "served_request", 1,
            lambda context, out: out.SetAtIndex(0, self._held(context).request_id),
            prerequisites_of_calc={self.abstract_state_ticket(self._latched)})

    def _held(self, context: Context) -> Latched:
        return context.get_abstract_state(self._latched).get_value()

    def _recent_touches(self, context: Context) -> RecentTouches:
        """The readings held, with this sample's touches in place of older ones."""
        readings = context.get_abstract_state(self._recent).get_value().readings
        flags = self._in_contact_port.Eval(context)
        if not np.any(flags >= 0.5):
            return RecentTouches(readings)
        t = context.get_time()
        q_arm = self._arm_port.Eval(context)[:self._kinematics.num_arm_positions].copy()
        q_hand = self._hand_port.Eval(context)[:self._kinematics.num_hand_positions].copy()
        p_FC = np.reshape(self._p_port.Eval(context), (-1, 3))
        n_F = np.reshape(self._n_port.Eval(context), (-1, 3))
        return RecentTouches(tuple(
            TouchReading(t, q_arm, q_hand, p_FC[i].copy(), n_F[i].copy()) if flags[i] >= 0.5
            else old for i, old in enumerate(readings)))

    def _update(self, context: Context, state: State) -> None:
        recent = self._recent_touches(context)
        state.get_mutable_abstract_state(self._recent).set_value(recent)
        request = self._request_port.Eval(context)
        if request.request_id <= self._held(context).request_id:
            return
        t = context.get_time()
        readings = [r if r is not None and t - r.t <= TOUCH_HOLD + 1e-9 else None
                    for r in recent.readings]
        rng = np.random.default_rng([self._noise.seed, NOISE_STREAM, request.request_id])
        contacts = world_contacts(self._kinematics, readings, encoder_sigma=self._noise.sigma,
                                  rng=rng)
        base = request.compensated
        X_WN = self._X_WO_nominal.multiply(base.transform())
        estimate = estimate_pose_error(self._object, X_WN, contacts,
                                       components=request.components)
        if estimate.valid:
            total = base.then(estimate.as_pose_error())
            estimate = replace(estimate, dx=total.dx, dy=total.dy, dtheta=total.dtheta)
        elif contacts or request.swept:
            points = X_WN.inverse().multiply(
                np.reshape([c.point for c in contacts], (-1, 3)).T).T
            found = search_pose(self._object, points, tuple(request.swept),
                                turn=request.components != "position")
            estimate = replace(estimate, search=base.then(found.error),
                               notes=estimate.notes + (found.describe(),))
        state.get_mutable_abstract_state(self._latched).set_value(
            Latched(request.request_id, tuple(contacts), estimate))

    def _calc_estimate(self, context: Context, out: AbstractValue) -> None:
        out.set_value(self._held(context).estimate)

    def _calc_pose_error(self, context: Context, out: BasicVector) -> None:
        estimate = self._held(context).estimate
        out.SetFromVector([estimate.dx, estimate.dy, estimate.dtheta,
                           1.0 if estimate.valid else 0.0, estimate.residual_rms])
