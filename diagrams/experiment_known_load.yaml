# The paper's known-load experiment (section 4.1): `spft experiment known-load`.
# spft_drake.experiments.scenario.KnownLoadScenario; the station part starts
# from diagrams/station.yaml and names only what it changes. SI units.

station:
  # The paper computes the expected wrench with g = 10 m/s^2: so does this
  # run, for the plant and the estimator's model alike.
  gravity: 10.0

# The n = 18 calibration of the unloaded platform (poses of
# spft_drake.core.calibration_poses), 200 samples averaged per pose.
calibration:
  n_poses: 18
  samples_per_pose: 200

motion:
  max_speed: 0.03
  max_angular_speed: 0.06
  settle_time: 0.3

# Hung after calibration: 15 kg at the through-hole [302.874, -175.192,
# 89.64] mm in P (models/multibody.yaml).
load: known_load_15kg
# The paper's pose {0, 0, 0, 0, 0, 0}: the home pose.
pose_offset: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
# Measurements per set: the first 1000 give Tables 2 and 3, the next 1000
# are checked against the first set's bounds.
samples: 1000

# --quick (what the tests run): fewer poses and samples, faster moves.
quick: |
  calibration: {n_poses: 6, samples_per_pose: 50}
  motion: {max_speed: 0.1, max_angular_speed: 0.3, settle_time: 0.1}
  samples: 300
