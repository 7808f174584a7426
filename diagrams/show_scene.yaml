# The open hand held over the Φ72 mm sphere, which stands 12 mm off its nominal spot.
# Load with adagrasp_drake.cli.load_scene_config or `adagrasp show --scenario diagrams/show_scene.yaml`.
# plant: is Drake's MultibodyPlantConfig (any of its fields may be set).
object: sphere_d72
pose_error:
  dx_mm: 12.0
  dy_mm: -5.0
  dtheta_deg: 0.0
plant:
  time_step: 0.001
  discrete_contact_approximation: sap
  contact_model: hydroelastic_with_fallback
layout:
  table_xyz_mm: [600.0, 0.0, 0.0]
  object_xy_mm: [0.0, 0.0]
  object_yaw_deg: 0.0
