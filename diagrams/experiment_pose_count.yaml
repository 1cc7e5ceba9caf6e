# The paper's study of the number of calibration poses (section 2.3.2,
# Fig. 6): `spft experiment pose-count`.
# spft_drake.experiments.scenario.PoseCountScenario; the station part starts
# from diagrams/station.yaml and names only what it changes. SI units.

# A pool of uniformly random unloaded poses, simulated once: calibrations
# are drawn from the first `calibration_pool`, each checked on the
# `validation_poses` others (the paper: 50). Each pose is averaged over
# 200 samples, as in the paper.
samples_per_pose: 200
calibration_pool: 60
validation_poses: 50
workspace_fraction: 1.0

# n = 3 ... 24 as in the paper; Monte Carlo draws of n poses from the pool per n.
min_poses: 3
max_poses: 24
draws: 400
# n is enough once the median fluctuation of every component stays within
# 10 % of its value at n = 24.
plateau_tolerance: 0.1
seed: 5

# Random poses lie far apart: quicker moves than the calibration run's
# (peak acceleration stays below 0.2 m/s^2), the same settling.
motion:
  max_speed: 0.05
  max_angular_speed: 0.1
  settle_time: 0.3

# --quick (what the tests run): a small pool, few samples and draws.
quick: |
  samples_per_pose: 40
  calibration_pool: 12
  validation_poses: 10
  min_poses: 3
  max_poses: 10
  draws: 60
  motion: {max_speed: 0.1, max_angular_speed: 0.3, settle_time: 0.1}
