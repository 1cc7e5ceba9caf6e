# Dynamic accuracy: `spft experiment bandwidth`
# (spft_drake.experiments.bandwidth). A sine at the operator point, one axis
# of P at a time, over a logarithmic sweep; the estimated wrench (with and
# without the inertial compensation) against the true one. The estimator
# runs at the sensors' rate (forward kinematics every sample, as on the
# machine) and every sample is logged; the gravity model is the design
# data's (no calibration run). SI units: Hz, s, N, N·m, m, rad.
scenario: alignment.yaml
# YAML laid over the alignment scenario: another platform, payload or pose, e.g.
# "station: {platform: examples/compact_hexapod.yaml}".
alignment: ""
axes: [fx, fy, fz, mx, my, mz]

# 0.2 Hz to 200 Hz, five points a decade (16 frequencies): well below 1 Hz to
# beyond the platform's natural frequencies (40-110 Hz with the demo's
# component; the sensors' Nyquist frequency is 500 Hz). The window holds at
# least 2 whole periods and 1.5 s (so 300 periods at 200 Hz), after 0.3 s.
sweep:
  min_frequency: 0.2
  max_frequency: 200.0
  points_per_decade: 5
  periods: 2
  min_window: 1.5
  settle: 0.3

# Held by the servos: half the intention's thresholds (60 N, 25 N·m) and less.
held: {force: 30.0, torque: 10.0}

# Moving: a steady 75 N push along x (15 N over the threshold: 3.75 mm/s with
# the admittance's 2.5e-4 m/s per N) plus a 10 N / 4 N·m sine; the longest run
# (0.2 Hz: 2 periods after 1 s) travels 41 mm, from 25 mm before the start.
moving:
  enabled: true
  push: 75.0
  direction: [1.0, 0.0, 0.0]
  force: 10.0
  torque: 4.0
  settle: 1.0
  start_offset: [-0.025, 0.0, 0.0, 0.0, 0.0, 0.0]

seed: 1

# --quick (what the tests run): two axes, three frequencies (1, 10, 100 Hz:
# below the natural frequencies and beyond the first), short windows.
quick: |
  axes: [fx, mz]
  sweep: {min_frequency: 1.0, max_frequency: 100.0, points_per_decade: 1, periods: 2, min_window: 0.5, settle: 0.2}
  moving: {settle: 0.6, start_offset: [-0.01, 0.0, 0.0, 0.0, 0.0, 0.0]}
