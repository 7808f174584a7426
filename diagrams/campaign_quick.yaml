# A quick look at the success-rate campaign: one object of each of the paper's four shapes, two
# grasps per pose-error range (ranges from each object's compensation rule, as in
# campaign_paper.yaml), the force-coordination baseline against the adaptive strategy: 48 trials.
#   adagrasp campaign diagrams/campaign_quick.yaml --store quick.sqlite && adagrasp report quick.sqlite
objects: [sphere_d72, cylinder_d50_h120, cuboid_50x50x100, frustum_d40_d70_h90]
strategies: [force_coordination, adaptive]
trials_per_cell: 2
seed: 2026
trial_time_limit_s: 900
