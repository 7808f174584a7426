"""The robot's joint names, in the orders the plant's ports use."""

from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex

from adagrasp_drake.robot import hand

ARM_JOINTS = tuple(f"arm_joint_{i}" for i in range(1, 8))
"""The arm's seven joints, base to flange."""


def actuated_joint_names(plant: MultibodyPlant, model: ModelInstanceIndex) -> list[str]:
    """Joint names in the order of ``plant.get_desired_state_input_port(model)``."""
    return [
        plant.get_joint_actuator(i).joint().name() for i in plant.GetJointActuatorIndices(model)
    ]


def finger_joint_names() -> list[str]:
    """The hand's 15 actuated joints, finger by finger (abduction, proximal, middle)."""
    return [j for f in hand.FINGERS for j in hand.FingerNames(f).actuated_joints]
