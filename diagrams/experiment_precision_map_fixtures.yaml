# The precision study with the assembly fixtures (paper 4.2.2, Fig. 11):
# applied on top of experiment_precision_map.yaml by
# `spft experiment precision-map --fixtures`. Names only what changes.

# The 1912.09 N moving rigid system.
station:
  fixtures: true

# +-30 mm in 10 mm steps, +-3 deg in 1 deg steps (the paper's ranges).
translation_range: 0.03
rotation_range_deg: 3.0

quick: |
  calibration: {n_poses: 6, samples_per_pose: 50}
  motion: {max_speed: 0.1, max_angular_speed: 0.3, settle_time: 0.1}
  samples: 100
  axes: [y, alpha]
  translation_step: 0.03
  rotation_step_deg: 3.0
