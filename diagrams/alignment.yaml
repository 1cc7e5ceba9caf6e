# The closed-loop alignment scenario (spft_drake.alignment.scenario.AlignmentScenario):
# what `make demo` and `spft simulate diagrams/alignment.yaml` run.
# Station keys not named here come from diagrams/station.yaml (sensor figures).
# SI units: m, rad, N, N·m, s.

station:
  # The component being aligned sits on the platform, its barycenter off the axis.
  payloads: [off_axis_component]

estimator:
  # FK every 5 ms, 1 ms before the intention's ticks: at those ticks the pose is
  # the sample before last's, as a 1 kHz solve would show, for a fifth of the
  # Python calls (every sample is still seen by the fault monitor's window).
  # On hardware (--hardware) FK solves every sample, for the 1 ms checks there.
  forward_kinematics: {sample_period: 0.005, offset: 0.004}
  gravity_compensation: {model_update_period: 0.1}
  # The inertial wrench of the moving rigid system and of the legs
  # (spft_drake.systems.dynamic_compensation), from the controller's
  # set-point 12 ms back: on this station the least force error at the
  # intention's samples (measure it again for another machine).
  dynamic_compensation:
    enabled: true
    delay: 0.012
    # I_C of platform + fixtures + payloads about their barycenter, in P, and
    # the legs' own inertias: left empty, they come from the machine's
    # multibody model (spft_drake.stations.machine.Machine), whatever the
    # platform file. A real machine's CAD figures go here: nine numbers row by
    # row (kg·m^2) and one number (kg·m^2).
    rotational_inertia: []
    legs: true
    leg_own_inertia: null
  intention:
    # A push is decided at 200 Hz: ample for a person's hand (the reaction
    # delay is 150 ms), and the compensated wrench, computed only when read,
    # then costs a fifth of what it would at the estimator's 1 kHz.
    sample_period: 0.005
    debounce_time: 0.02
    # Thresholds of the paper (section 4.3).
    force_threshold: 60.0
    torque_threshold: 25.0
    release_fraction: 0.8
    # Low-pass before deciding: 0.1 s leaves ~0.35 N (z: ~1 N) and ~0.23 N·m of
    # the load cells' noise (5 N, 14 N, 3.3 N·m per 1 kHz sample), which the
    # admittance turns into speed while the operator creeps up to the mark
    # (in a reduced model of the loop, 0.05 s lands ~30 % further from it).
    filter_time_constant: 0.1

calibration:
  run: true
  n_poses: 18
  # The paper's model (w, C) leaves the legs' weight in the compensated
  # wrench (tens of N, pose-dependent); the extended model fits it too, and
  # the load-cell offsets, from the same 18 unloaded poses.
  gravity_model: extended
  timing: {settle_time: 0.3, average_time: 0.2, max_speed: 0.04, max_angular_speed: 0.1}

controller:
  period: 0.005                 # the motion law at the intention's rate; a 1 kHz ramp between
  command_period: 0.001
  admittance:
    translation_gain: 2.5e-4      # m/s per N beyond the threshold
    rotation_gain: 2.0e-3         # rad/s per N·m beyond the threshold
    max_speed: 0.02
    max_angular_speed: 0.0349     # 2 deg/s
    max_acceleration: 0.05
    max_angular_acceleration: 0.0873
    stroke_margin: 0.002
    # A protective stop, and the approach to a workspace or stroke wall, brake at these:
    # 20 mm/s and 2 deg/s come to rest in 10 ms (two updates), never in one step.
    stop_deceleration: 2.0            # m/s^2 (40 x max_acceleration)
    stop_angular_deceleration: 4.0    # rad/s^2

# The safety layer (spft_drake.core.fault_monitor.FaultMonitorConfig; docs/safety.md).
# Its rated limits come from the platform file's `ratings:`; what is left here are the
# monitor's own numbers, at their defaults.
fault_monitor:
  enabled: true
  load_cell_step_limit: 1000.0      # N between two samples: a spike
  force_limit_factor: 4.0           # x the intention's thresholds: 240 N, 100 N·m
  torque_limit_factor: 4.0
  drift_limit: 25.0                 # N of one cell's error, at rest, before it moves anything
  flat_samples: 5                   # exact repeats of a noisy cell's reading

operator:
  handle_point: [0.4, 0.0, 0.35]
  seed: 3
  start_delay: 0.5
  behaviour:
    period: 0.005
    # Once let go, take hold again only beyond 2x the tolerances (0.08 mm,
    # 0.008 deg: inside the acceptance below).
    regrip_factor: 2.0
    operator:
      # Velocity tracking (spft_drake.core.operator_model.push_step): want
      # min(max, error / approach_time) towards the target (not below the
      # minimum), adjust the push integrally from the speed seen.
      push_law: velocity_tracking
      max_force: 150.0
      max_torque: 40.0
      first_force: 60.0             # push on taking hold, about the threshold
      first_torque: 25.0
      approach_time: 1.5
      max_approach_speed: 0.01      # 10 mm/s
      min_approach_speed: 4.0e-4    # 0.4 mm/s
      max_approach_angular_speed: 0.01745   # 1 deg/s
      min_approach_angular_speed: 6.98e-4   # 0.04 deg/s
      force_gain: 12000.0           # N/s per m/s short of the wanted speed
      torque_gain: 1500.0           # N·m/s per rad/s
      speed_time_constant: 0.05
      anticipation: 0.17            # let go when about to reach the mark this far ahead
      # A correction (within 5 tolerances: 0.2 mm, 0.02 deg) starts at 0.9 x the first push
      # and eases up past the threshold: at the threshold's own speed it would overshoot
      # within the reaction delay.
      correction_fraction: 0.9
      correction_band: 5.0
      position_tolerance: 4.0e-5    # 0.04 mm
      orientation_tolerance: 6.98e-5   # 0.004 deg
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
