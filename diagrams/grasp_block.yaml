# Paper experiment 4: the 31 x 62 x 100 mm block -5 mm along x, 5 mm along y and turned 30 deg.
# The paper: impedance control alone drops it; the adaptive grasp turns the arm, pre-grasps
# again for the position, and succeeds.
# Run: adagrasp grasp diagrams/grasp_block.yaml [--strategy impedance]
object: block_31x62x100
pose_error: {dx_mm: -5.0, dy_mm: 5.0, dtheta_deg: 30.0}
strategy: adaptive
seed: 0
