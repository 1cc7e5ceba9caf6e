# Two reference platforms carrying one 3 m component, 2.5 m apart
# (spft_drake.stations.cooperative_scenario.CooperativeScenario; issue 36).
# Load with load_cooperative_scenario(); build with MakeCooperativeStation.
#
# World W: origin on the floor midway between the bases, x from the left
# platform to the right one, z up. Each platform is a whole station scenario
# (platform file, fixtures, sensors with their own seeds, as-built draws,
# faults), placed by its base pose; the plant and gravity are this file's.

cell:
  component: long_component.yaml
  # The component's frame C with both platforms at home: its bottom face on the
  # fixtures' top (0.455 m above P), level, midway between the bases.
  component_pose: [0.0, 0.0, 1.155, 0.0, 0.0, 0.0]
  # The plant holds the start this long before t = 0, so that the legs have
  # taken up the component's weight when a run starts.
  settle_time: 0.3

  platforms:
    - name: left
      base_pose: [-1.25, 0.0, 0.0, 0.0, 0.0, 0.0]
      # Where the base really stands, and how the fixture holding the component
      # is mounted, against the nominal (m, rad): the cooperative study varies them.
      base_pose_error: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      fixture_error: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      station:
        platform: reference_platform.yaml
        fixtures: true
        sensors:
          # As diagrams/station.yaml (the paper's scatter), each platform its own seed.
          load_cell_noise_std: 4.939
          load_cell_common_noise_std: 1.731
          seed: 11
        as_built: {seed: 12}
    - name: right
      base_pose: [1.25, 0.0, 0.0, 0.0, 0.0, 0.0]
      base_pose_error: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      fixture_error: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      station:
        platform: reference_platform.yaml
        fixtures: true
        sensors:
          load_cell_noise_std: 4.939
          load_cell_common_noise_std: 1.731
          seed: 21
        as_built: {seed: 22}

  plant_config:
    time_step: 0.001
    discrete_contact_approximation: sap
    use_sampled_output_ports: false

  visualization:
    publish_period: 0.03125
    newtons_per_meter: 200.0

# --- The run (spft_drake.cooperative.scenario.CooperativeRunScenario) ---
# Each platform's chain is an alignment run's: FK 1 ms before each 5 ms tick,
# G f, its own gravity model (fitted to its design without the component: what
# calibrating it before the component is mounted gives). One intention and
# one motion law move the component; every platform follows it on the same tick.
estimator:
  # Each solve's forces are the mean of the 4 load-cell samples since the last
  # (half the noise of one): far from the operator point, the other platform's
  # force noise turns into moment noise there (2.45 m of lever here).
  forward_kinematics: {sample_period: 0.005, offset: 0.004, force_samples: 4}
  # The push less the inertia of everything that moves with the component (the
  # component and each platform's platform and fixtures, 790 kg here, and the
  # legs' swing), moving as the legs' servos move it: the component rings on
  # the legs at 28-39 Hz, so the set-point some ms back misses a third of the
  # inertia at 14 Hz and lags it (servo_model: core.servo_response, driven by
  # every platform's leg commands). delay: the load cells' lag behind it.
  dynamic_compensation: {enabled: true, servo_model: true, delay: 0.002}
  intention:
    sample_period: 0.005
    debounce_time: 0.02
    force_threshold: 60.0
    torque_threshold: 25.0
    release_fraction: 0.8
    filter_time_constant: 0.1
gravity_model: extended
controller:
  period: 0.005
  command_period: 0.001
  admittance:
    translation_gain: 2.5e-4
    rotation_gain: 5.0e-4
    max_speed: 0.02
    # Turning about the reference point moves the far platform 2.8 m away. The
    # run caps both angular limits at the translational ones over that
    # distance (here 0.0071 rad/s and 0.0177 rad/s^2), so that no platform
    # moves faster than max_speed and max_acceleration: a single platform's
    # 0.0349 and 0.0873 would swing it at 99 mm/s, and the operator's reaction
    # overshoots.
    max_angular_speed: 0.008
    max_acceleration: 0.05
    max_angular_acceleration: 0.02
    stroke_margin: 0.002
    stop_deceleration: 2.0
    stop_angular_deceleration: 4.0
# The internal-wrench loop: each fixture moves along the internal wrench it
# measures (m/(N s), rad/(N m s)), at most 2 mm and 0.17 deg from the layout's.
internal_wrench:
  enabled: true
  force_gain: 3.0e-7
  moment_gain: 1.0e-6
  max_offset: 0.002
  max_angle: 0.003
# Each platform's fault monitor (spft_drake.core.fault_monitor.FaultMonitorConfig,
# docs/safety.md): its limbs, FK and station; the push on the first platform's,
# where it is reported. A fault on either stops both: one motion law decelerates
# the component, and every platform follows it.
fault_monitor:
  enabled: true
  load_cell_step_limit: 1000.0
  force_limit_factor: 4.0
  torque_limit_factor: 4.0
  drift_limit: 25.0
  flat_samples: 5
# The operator pushes a handle on the component's top, near its mating end
# (in C); the push is judged there, and the component turns about its
# reference point (the mating end's centre).
operator:
  handle_point: [1.2, 0.0, 0.4]
  seed: 3
  start_delay: 0.5
  behaviour:
    period: 0.005
    regrip_factor: 2.0
    operator:
      push_law: velocity_tracking
      max_force: 150.0
      max_torque: 40.0
      first_force: 60.0
      first_torque: 25.0
      approach_time: 1.5
      max_approach_speed: 0.01
      min_approach_speed: 4.0e-4
      max_approach_angular_speed: 0.01745
      min_approach_angular_speed: 6.98e-4
      force_gain: 12000.0
      torque_gain: 1500.0
      speed_time_constant: 0.05
      anticipation: 0.17
      correction_fraction: 0.9
      correction_band: 5.0
      position_tolerance: 4.0e-5
      orientation_tolerance: 6.98e-5
      reaction_delay: 0.15
      tremor_force: 1.0
      tremor_torque: 0.3
operator_point: []
pivot: []
# The component's start and target, from its nominal pose (m, rad, in W): the
# target within the first platform's shrunk box (20 mm sideways, 0.46 deg of
# yaw and pitch: the far platform must stay in its own).
start_pose_offset: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
target_pose_offset: [0.012, -0.008, 0.006, 0.0035, -0.0026, 0.0175]
max_alignment_time: 60.0
hold_after_aligned: 1.0
position_tolerance: 1.0e-4
orientation_tolerance: 1.745e-4
log_period: 0.005
