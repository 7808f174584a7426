"""The robot: the hand's numbers and model generator, joint names, finger kinematics, the arm's
inverse kinematics and joint motions. May import ``objects``; never a Drake system or diagram."""
