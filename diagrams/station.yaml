# The simulated Stewart station (spft_drake.stations.scenario.StationScenario).
# Load with spft_drake.stations.load_scenario(); build with MakeStewartStation.

platform: reference_platform.yaml
fixtures: false
payloads: []
initial_pose_offset: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]

# Discrete SAP plant at 1 ms: the ball constraints closing the legs need it
# (continuous plants ignore them, TAMSI refuses them).
# Unsampled output ports: the plant steps in a discrete update, so Drake does
# not ask every Python system for witness functions after each step (an
# unrestricted update would); the sensors read the same either way (docs/drake.md,
# section Unsampled output ports; tests/test_plant_output_sampling.py).
plant_config:
  time_step: 0.001
  discrete_contact_approximation: sap
  use_sampled_output_ports: false

sensors:
  sample_rate: 1000.0
  # The paper's resolution (Table 1): 0.05 mm.
  encoder_resolution: 5.0e-5
  encoder_noise_std: 0.0
  # Load-cell noise, chosen so the known-load experiment (paper 4.1) scatters
  # like the paper's: S_FM = 13.668 N on the force magnitude, S_M = 3.3 N·m
  # on Mx, My. With f = f_true + s n + s_c n_c (six independent draws n, one
  # common-mode draw n_c), Cov(G f) = s^2 G G^T + s_c^2 (G 1)(G 1)^T. At the
  # home pose (G G^T) = diag(0.796, 0.796, 4.409, 0.446, 0.446, 0.318) (to
  # 1e-3, off-diagonal terms vanish by symmetry) and G 1 = [0, 0, 5.143, 0, 0, 0], so
  #   s   = 3.3 / sqrt(0.4464)                        = 4.939 N
  #   s_c = sqrt(13.668^2 - s^2 4.4087) / 5.1432      = 1.731 N
  # which leaves M_z at 2.79 N·m (paper 3.74). Independent noise alone would
  # give 10.4 N on the force at 3.3 N·m: the paper's ratio needs the
  # common-mode part. Code: spft_drake/stations/noise_budget.py (a test
  # checks these numbers against it and by Monte Carlo).
  load_cell_noise_std: 4.939
  load_cell_common_noise_std: 1.731
  load_cell_offset: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  load_cell_gain_error: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  seed: 1

# The nominal machine: no manufacturing error. E.g. joint_centre_std: 2.0e-4
# for 0.2 mm per axis; encoder_offset_std: 3.0e-4 for encoders whose zero is
# off by 0.3 mm (the servo closes on them). `platform: FILE` builds the machine
# to another file than the one the estimator reads (station.platform): the
# drawing here, its kinematic calibration there (spft calibrate-kinematics).
as_built:
  joint_centre_std: 0.0
  load_cell_offset_std: 0.0
  load_cell_gain_std: 0.0
  encoder_offset_std: 0.0
  platform: ""
  seed: 2

visualization:
  publish_period: 0.03125
  newtons_per_meter: 200.0
