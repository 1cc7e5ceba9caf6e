# Tolerance analysis across as-built machines: `spft experiment tolerance`
# (spft_drake.experiments.tolerance). The station part starts from
# diagrams/station.yaml and names only what it changes. SI units.

# The tolerances every machine is drawn from (standard deviations): joint
# centres per axis (m), load-cell offsets (N) and relative gains, the legs'
# masses (relative). Machine i draws them, and its sensor noise, with seed
# `seed + i`: rerun one alone with --set "{machines: 1, seed: SEED}".
station:
  as_built:
    joint_centre_std: 2.0e-4
    load_cell_offset_std: 5.0
    load_cell_gain_std: 0.005
    leg_mass_std: 0.05
machines: 40
seed: 1000

# Each machine's n = 18 gravity calibration (the paper's), 200 samples a pose.
calibration:
  n_poses: 18
  samples_per_pose: 200

# Held-out poses, uniform over the workspace and the same on every machine,
# checked unloaded and with the 15 kg known load hung.
held_out:
  poses: 10
  samples_per_pose: 200
  load: known_load_15kg
  seed: 5

# What a machine must hold at its worst held-out pose.
targets:
  force: 10.0
  torque: 2.0

motion:
  max_speed: 0.1
  max_angular_speed: 0.3
  settle_time: 0.2

# A machine whose task raises on purpose (the engine's error path); -1: none.
fail_machine: -1

# --quick (what the tests run): two machines, short calibrations.
quick: |
  machines: 2
  calibration: {n_poses: 8, samples_per_pose: 20}
  held_out: {poses: 2, samples_per_pose: 20}
  motion: {max_speed: 0.15, max_angular_speed: 0.5, settle_time: 0.1}
