"""World contact points as the robot knows them: measured joint angles and the tactile skin.

As in the paper, a contact point in the world is the fingertip's tactile location carried through
the arm-hand forward kinematics at the *measured* joint angles (optionally with encoder noise),
never the simulator's own contact point. The kinematics run on a context of the robot's plant in
which only the arm and hand joints are set; the object's pose in it is never read.
"""

from __future__ import annotations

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


def world_contacts(kinematics: RobotKinematics, q_arm, q_hand, in_contact, p_FC, n_F, *,
                   encoder_sigma: float = 0.0, rng: np.random.Generator | None = None
                   ) -> list[Contact]:
    """The touching fingertips' contacts in the world: ``X_WF(q) · p_FC`` and ``R_WF · n_F``.

    ``in_contact`` (per finger, 0/1), ``p_FC`` and ``n_F`` (3 per finger, fingertip frames, m) are
    the TactileSensor's outputs. ``encoder_sigma`` (rad) adds Gaussian noise to every measured
    joint angle first (``rng`` then required).
    """
    q_arm = np.asarray(q_arm, dtype=float)
    q_hand = np.asarray(q_hand, dtype=float)
    if encoder_sigma < 0 or not np.isfinite(encoder_sigma):
        raise ValueError(f"encoder_sigma must be a finite number >= 0 rad, got {encoder_sigma!r}")
    if encoder_sigma > 0:
        if rng is None:
            raise ValueError("encoder noise needs an rng")
        q_arm = q_arm + rng.normal(0.0, encoder_sigma, q_arm.shape)
        q_hand = q_hand + rng.normal(0.0, encoder_sigma, q_hand.shape)
    p_FC = np.asarray(p_FC, dtype=float).reshape(-1, 3)
    n_F = np.asarray(n_F, dtype=float).reshape(-1, 3)
    contacts = []
    for i, X_WF in enumerate(kinematics.fingertip_poses(q_arm, q_hand)):
        if in_contact[i] >= 0.5:
            normal = X_WF.rotation().multiply(n_F[i])
            contacts.append(Contact(point=X_WF.multiply(p_FC[i]),
                                    normal=normal / np.linalg.norm(normal),
                                    finger=kinematics.fingers[i]))
    return contacts
