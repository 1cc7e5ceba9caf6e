# Kinematic calibration of an as-built machine on the simulated station:
# `spft experiment kinematics` (spft_drake.experiments.kinematics). The
# station part starts from diagrams/station.yaml and names only what it
# changes. SI units (m, rad, s).

# The machine as built: every joint centre off by 0.3 mm per axis (std) and
# each encoder's zero off by 0.3 mm (std), drawn with this seed. The
# estimator is told the drawing (station.platform) until it is calibrated.
station:
  as_built:
    joint_centre_std: 3.0e-4
    encoder_offset_std: 3.0e-4
    seed: 7

# Measurement poses chosen for a well-conditioned fit (greedy D-optimal over
# the workspace box): at least `poses`, and as many more as it takes for the
# FK error the design predicts (3x the largest RMS over the workspace) to be
# within the targets, 0.02 mm and 0.002 deg (3.4907e-5 rad); targets 0: just
# `poses`. The encoders' 0.05 mm quantum is the largest error in each
# reading: the reference platform needs about 190 poses, a compact one more.
design:
  poses: 100
  target_translation: 2.0e-5
  target_rotation: 3.4906585039886593e-05
  max_poses: 1500
  candidates: 3000
  seed: 0
samples_per_pose: 20

# The laser tracker: 0.01 mm per axis and 0.001 deg (in rad), the defaults of
# spft calibrate-kinematics.
tracker:
  position_std: 1.0e-5
  rotation_std: 1.7453292519943295e-05
  seed: 11

# Held-out poses of the FK check (besides the box's 64 corners).
evaluation_poses: 2000

# The gravity calibration (18 poses) and held-out unloaded poses on the
# station, with the fixtures, estimated with each file. Load-cell noise off:
# the geometry's share of the wrench error is a few tenths of a newton, well
# under the noise's (the known-load experiment's subject).
wrench:
  calibration_poses: 18
  held_out_poses: 30
  samples_per_pose: 20
  gravity_model: extended
  load_cell_noise: false
  seed: 3

# Further machines of the same tolerances, measured synthetically at the
# same poses: are the reported standard errors honest?
monte_carlo:
  machines: 20
  seed: 100

# Quick moves between far-apart poses (peak acceleration about 0.7 m/s^2).
motion:
  max_speed: 0.15
  max_angular_speed: 0.5
  settle_time: 0.3

# --quick (what the tests run): few poses, short windows.
quick: |
  design: {poses: 24, target_translation: 0.0, candidates: 600}
  samples_per_pose: 5
  evaluation_poses: 200
  wrench: {calibration_poses: 8, held_out_poses: 3, samples_per_pose: 5}
  monte_carlo: {machines: 3}
  motion: {settle_time: 0.2}
