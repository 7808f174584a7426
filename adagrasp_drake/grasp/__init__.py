"""Grasps without dynamics: Q-distance, grasp forces, planned grasps, the kinematic grasp under a
pose error, quality maps, the compensation thresholds read off them, the compensation table and
decision, robust quality. May import ``objects`` and ``robot``."""
