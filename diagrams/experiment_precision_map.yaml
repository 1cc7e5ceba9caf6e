# The paper's precision study across the workspace (section 4.2.1, Fig. 9):
# `spft experiment precision-map`; `--fixtures` applies
# experiment_precision_map_fixtures.yaml on top (4.2.2, Fig. 11).
# spft_drake.experiments.scenario.PrecisionMapScenario; the station part
# starts from diagrams/station.yaml and names only what it changes. SI units
# (angles in degrees where a key says _deg).

# The n = 18 calibration of the unloaded platform, 200 samples per pose.
calibration:
  n_poses: 18
  samples_per_pose: 200

motion:
  max_speed: 0.03
  max_angular_speed: 0.06
  settle_time: 0.3

# Unloaded, as in the paper: the expected wrench is zero. A payload name of
# models/multibody.yaml (e.g. known_load_15kg) hangs it for the sweeps.
load: ""
# Measurements per pose (the paper: 500).
samples: 500

# One degree of freedom at a time: x, y, z over +-40 mm in 10 mm steps, the
# angles over +-5 deg in 1 deg steps.
axes: [x, y, z, alpha, beta, gamma]
translation_range: 0.04
translation_step: 0.01
rotation_range_deg: 5.0
rotation_step_deg: 1.0

# The paper's w [S_G; C x S_G] model; --gravity-model overrides.
gravity_model: paper

# --quick (what the tests run): fewer poses and samples, faster moves.
quick: |
  calibration: {n_poses: 6, samples_per_pose: 50}
  motion: {max_speed: 0.1, max_angular_speed: 0.3, settle_time: 0.1}
  samples: 100
  axes: [x, alpha]
  translation_step: 0.04
  rotation_step_deg: 5.0
