# Paper experiment 1: the Φ72 mm sphere 15 mm along x and -10 mm along y off its nominal spot.
# The paper: finger compensation succeeds where force coordination alone fails.
# Run: adagrasp grasp diagrams/grasp_sphere_finger.yaml [--strategy force_coordination]
object: sphere_d72
pose_error: {dx_mm: 15.0, dy_mm: -10.0, dtheta_deg: 0.0}
strategy: adaptive
seed: 0
