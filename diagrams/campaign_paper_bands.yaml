# The paper's success-rate campaign on fixed pose-error bands, so that the comparison does not
# lean on the adaptive strategy's own rule: the 15 objects of campaign_paper.yaml, six grasps in
# each of three bands of the shift dp (0-10, 10-20, 20-30 mm, the direction uniform), turns of
# non-rotating bodies uniform within +-30 deg (clipped to half the symmetry period), the
# force-coordination baseline against the adaptive strategy on the same poses and seeds. Errors
# that put the object inside the open hand are redrawn at planning time (the report counts them).
#   adagrasp campaign diagrams/campaign_paper_bands.yaml --store bands.sqlite
#   adagrasp report bands.sqlite
objects: [sphere_d50, sphere_d60, sphere_d72, sphere_d80,
          cylinder_d35_h150, cylinder_d40_h200, cylinder_d50_h120, cylinder_d60_h80,
          cuboid_30x45x90, cuboid_50x50x100, cuboid_60x80x70, block_31x62x100,
          cone_d60_h100, frustum_d40_d70_h90, frustum_d60_d30_h100]
strategies: [force_coordination, adaptive]
trials_per_cell: 6
seed: 2026
trial_time_limit_s: 900
ranges:
- {name: dp_0_10, shift_min_mm: 0.0, shift_max_mm: 10.0, angle_max_deg: 30.0}
- {name: dp_10_20, shift_min_mm: 10.0, shift_max_mm: 20.0, angle_max_deg: 30.0}
- {name: dp_20_30, shift_min_mm: 20.0, shift_max_mm: 30.0, angle_max_deg: 30.0}
