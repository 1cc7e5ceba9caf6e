# The issue-6 static judgement: the paper's gravity model and the extended
# one (legs' weight + load-cell offsets) side by side on the same
# measurements: `spft experiment gravity-models`.
# spft_drake.experiments.gravity_models.GravityModelsScenario; the station
# part starts from diagrams/station.yaml and names only what it changes. SI
# units (angles in degrees where a key says _deg).

# The n = 18 calibration of the unloaded platform, 200 samples per pose, and
# the moves: as in experiment_precision_map.yaml, so the paper model's
# numbers here are the precision map's (same seeds).
calibration:
  n_poses: 18
  samples_per_pose: 200

motion:
  max_speed: 0.03
  max_angular_speed: 0.06
  settle_time: 0.3

# The precision map's sweeps, one parameter at a time, 500 samples per pose.
samples: 500
axes: [x, y, z, alpha, beta, gamma]
# `station.fixtures` is set per configuration: 773.16 N without fixtures
# (paper 4.2.1, +-40 mm and +-5 deg), 1912.09 N with them (4.2.2, +-30 mm
# and +-3 deg).
configurations: [without_fixtures, with_fixtures]
without_fixtures:
  translation_range: 0.04
  translation_step: 0.01
  rotation_range_deg: 5.0
  rotation_step_deg: 1.0
with_fixtures:
  translation_range: 0.03
  translation_step: 0.01
  rotation_range_deg: 3.0
  rotation_step_deg: 1.0

# Held out from identification: random poses moving all six parameters at
# once (uniform in the configuration's sweep ranges), measured with the
# noise seed sensors.seed + 100; then each known load (models/multibody.yaml
# payloads: the paper's 15 kg at the through-hole, and a 120 kg component
# 0.45 m above the platform) hung at the first load_poses of them, seeds
# + 101, + 102.
held_out:
  poses: 12
  samples: 500
  pose_seed: 6
  noise_seed_offset: 100
  loads: [known_load_15kg, off_axis_component]
  load_poses: 6
  load_samples: 1000

# The same calibration, sweeps, held-out poses and loads with the load
# cells' noise off (the encoders keep their 0.05 mm quantisation): each
# model's systematic error alone.
noise_free:
  enabled: true
  samples: 20
  station: "sensors: {load_cell_noise_std: 0.0, load_cell_common_noise_std: 0.0, encoder_noise_std: 0.0}"

# An as-built machine with seeded load-cell offsets (3 N standard deviation,
# station.as_built.seed): the offsets term absorbs them, the paper's model
# cannot. Calibration and sweeps only, with and without noise.
as_built_case:
  enabled: true
  configuration: without_fixtures
  station: "as_built: {load_cell_offset_std: 3.0}"

# The aim: the extended model's worst-pose error at most 1/10 of the paper
# model's on the force, 1/5 on the torque.
force_ratio_target: 0.1
torque_ratio_target: 0.2

# Monte Carlo draws of what an exact model would show with this noise.
noise_draws: 2000
seed: 6

# --quick (what the tests run): fewer poses and samples, faster moves.
quick: |
  calibration: {n_poses: 8, samples_per_pose: 50}
  motion: {max_speed: 0.1, max_angular_speed: 0.3, settle_time: 0.1}
  samples: 100
  axes: [x, alpha]
  without_fixtures: {translation_step: 0.04, rotation_step_deg: 5.0}
  with_fixtures: {translation_step: 0.03, rotation_step_deg: 3.0}
  held_out: {poses: 3, samples: 100, loads: [known_load_15kg], load_poses: 2, load_samples: 200}
  noise_free: {samples: 5}
  noise_draws: 500
