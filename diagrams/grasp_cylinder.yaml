# Paper experiment 3: the Φ40 x 200 mm cylinder -12 mm along x and -10 mm along y off its spot.
# The paper: impedance control alone fails, the adaptive grasp succeeds.
# Run: adagrasp grasp diagrams/grasp_cylinder.yaml [--strategy impedance]
object: cylinder_d40_h200
pose_error: {dx_mm: -12.0, dy_mm: -10.0, dtheta_deg: 0.0}
strategy: adaptive
seed: 0
