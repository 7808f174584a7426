"""Grasps without dynamics: Q-distance, grasp forces, planned grasps, the kinematic grasp under a
pose error, quality maps, the compensation table and rule, robust quality. May import ``objects``
and ``robot``."""
