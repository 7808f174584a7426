# Paper experiment 2: the Φ72 mm sphere 25 mm along x and -10 mm along y off its nominal spot.
# The paper: the error is too large for the fingers; the arm compensates, then the hand grasps.
# Run: adagrasp grasp diagrams/grasp_sphere_arm.yaml [--strategy force_coordination]
object: sphere_d72
pose_error: {dx_mm: 25.0, dy_mm: -10.0, dtheta_deg: 0.0}
strategy: adaptive
seed: 0
