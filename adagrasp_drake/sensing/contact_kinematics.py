"""World contact points as the robot knows them: measured joint angles and the tactile skin.

As in the paper, a contact point in the world is the fingertip's tactile location carried through
the arm-hand forward kinematics at the *measured* joint angles (optionally with encoder noise),
never the simulator's own contact point. The kinematics run on a context of the robot's plant in
which only the arm and hand joints are set; the object's pose in it is never read.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex

from adagrasp_drake.robot import hand
from adagrasp_drake.sensing.estimation import Contact


class RobotKinematics:
    """Fingertip frames in the world from measured arm and hand joint angles (rad)."""

    def __init__(self, plant: MultibodyPlant, arm: ModelInstanceIndex,
                 hand_model: ModelInstanceIndex, fingers=hand.FINGERS):
        self._plant = plant
        self._arm = arm
        self._hand = hand_model
        self._context = plant.CreateDefaultContext()
        self._tips = [plant.GetFrameByName(hand.FingerNames(f).tip_frame) for f in fingers]
        self.fingers = tuple(fingers)
        self.num_arm_positions = plant.num_positions(arm)
        self.num_hand_positions = plant.num_positions(hand_model)

    def fingertip_poses(self, q_arm, q_hand) -> list:
        """``X_WF`` of every fingertip frame at these joint angles."""
        self._plant.SetPositions(self._context, self._arm, np.asarray(q_arm, dtype=float))
        self._plant.SetPositions(self._context, self._hand, np.asarray(q_hand, dtype=float))
        return [tip.CalcPoseInWorld(self._context) for tip in self._tips]


@dataclass(frozen=True)
class TouchReading:
    """One fingertip's reported touch: when (``t``, s), the measured arm and hand joint angles
    then (rad) and the skin's contact location ``p_FC`` (m) and normal ``n_F`` (fingertip frame)."""

    t: float
    q_arm: np.ndarray
    q_hand: np.ndarray
    p_FC: np.ndarray
    n_F: np.ndarray


def world_contacts(kinematics: RobotKinematics, readings, *, encoder_sigma: float = 0.0,
                   rng: np.random.Generator | None = None) -> list[Contact]:
    """The contacts of the touching fingertips in the world: ``X_WF(q) · p_FC`` and
    ``R_WF · n_F``, each at the joint angles of its own reading.

    ``readings``: per finger of ``kinematics.fingers``, a :class:`TouchReading` or None (not
    touching). ``encoder_sigma`` (rad) adds Gaussian noise to every measured joint angle, one
    draw for all readings (``rng`` then required): an encoder's error changes slowly next to
    the readings' age.
    """
    if encoder_sigma < 0 or not np.isfinite(encoder_sigma):
        raise ValueError(f"encoder_sigma must be a finite number >= 0 rad, got {encoder_sigma!r}")
    noise_arm = np.zeros(kinematics.num_arm_positions)
    noise_hand = np.zeros(kinematics.num_hand_positions)
    if encoder_sigma > 0:
        if rng is None:
            raise ValueError("encoder noise needs an rng")
        noise_arm = rng.normal(0.0, encoder_sigma, noise_arm.shape)
        noise_hand = rng.normal(0.0, encoder_sigma, noise_hand.shape)
    contacts, poses = [], {}
    for i, reading in enumerate(readings):
        if reading is None:
            continue
        if reading.t not in poses:  # the readings of one sample share its joint angles
            poses[reading.t] = kinematics.fingertip_poses(
                np.asarray(reading.q_arm, dtype=float) + noise_arm,
                np.asarray(reading.q_hand, dtype=float) + noise_hand)
        X_WF = poses[reading.t][i]
        normal = X_WF.rotation().multiply(np.asarray(reading.n_F, dtype=float))
        contacts.append(Contact(point=X_WF.multiply(np.asarray(reading.p_FC, dtype=float)),
                                normal=normal / np.linalg.norm(normal),
                                finger=kinematics.fingers[i]))
    return contacts
