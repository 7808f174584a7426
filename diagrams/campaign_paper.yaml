# The paper's success-rate campaign: 15 objects of four shapes (spheres, cylinders, cuboids,
# cones/frustums), six grasps in each of three pose-error ranges, the force-coordination baseline
# against the adaptive strategy. Run it (resumable: start it again after any interruption) with
#   adagrasp campaign diagrams/campaign_paper.yaml --store paper.sqlite
# and read it with
#   adagrasp report paper.sqlite
# The ranges come from each object's compensation rule (diagrams/compensation.yaml): small
# dp <= eps1, medium eps1 < dp <= eps2, large eps2 < dp <= 50 mm; turns of non-rotating bodies up
# to theta_eps in the first two, up to half the symmetry period in the last.
objects: [sphere_d50, sphere_d60, sphere_d72, sphere_d80,
          cylinder_d35_h150, cylinder_d40_h200, cylinder_d50_h120, cylinder_d60_h80,
          cuboid_30x45x90, cuboid_50x50x100, cuboid_60x80x70, block_31x62x100,
          cone_d60_h100, frustum_d40_d70_h90, frustum_d60_d30_h100]
strategies: [force_coordination, adaptive]
trials_per_cell: 6
seed: 2026
trial_time_limit_s: 900
