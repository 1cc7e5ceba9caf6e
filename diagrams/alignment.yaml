# The closed-loop alignment scenario (spft_drake.alignment.scenario.AlignmentScenario):
# what `make demo` and `spft simulate diagrams/alignment.yaml` run.
# Station keys not named here come from diagrams/station.yaml (sensor figures).
# SI units: m, rad, N, N·m, s.

station:
  # The component being aligned sits on the platform, its barycenter off the axis.
  payloads: [off_axis_component]

estimator:
  forward_kinematics: {sample_period: 0.001}
  gravity_compensation: {model_update_period: 0.1}
  intention:
    sample_period: 0.001
    debounce_time: 0.02
    # Thresholds of the paper (section 4.3).
    force_threshold: 60.0
    torque_threshold: 25.0
    release_fraction: 0.8
    filter_time_constant: 0.05

calibration:
  run: true
  n_poses: 18
  timing: {settle_time: 0.3, average_time: 0.2, max_speed: 0.04, max_angular_speed: 0.1}

controller:
  period: 0.001
  admittance:
    translation_gain: 2.5e-4      # m/s per N beyond the threshold
    rotation_gain: 2.0e-3         # rad/s per N·m beyond the threshold
    max_speed: 0.02
    max_angular_speed: 0.0349     # 2 deg/s
    max_acceleration: 0.05
    max_angular_acceleration: 0.0873
    stroke_margin: 0.002

operator:
  handle_point: [0.4, 0.0, 0.35]
  seed: 3
  start_delay: 0.5
  behaviour:
    period: 0.005
    regrip_factor: 2.0
    operator:
      max_force: 150.0
      max_torque: 40.0
      min_force: 61.0
      min_torque: 25.5
      reaction_delay: 0.15
      tremor_force: 1.0
      tremor_torque: 0.3

# Alignment from tens of millimetres and a few degrees away.
start_pose_offset: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
target_pose_offset: [0.03, -0.02, 0.01, 0.0524, -0.0175, 0.0349]   # 3, 1, 2 deg
max_alignment_time: 90.0
hold_after_aligned: 1.0
log_period: 0.005
position_tolerance: 1.0e-4
orientation_tolerance: 1.745e-4
