# Two reference platforms carrying one 3 m component, 2.5 m apart
# (spft_drake.stations.cooperative_scenario.CooperativeScenario; issue 36).
# Load with load_cooperative_scenario(); build with MakeCooperativeStation.
#
# World W: origin on the floor midway between the bases, x from the left
# platform to the right one, z up. Each platform is a whole station scenario
# (platform file, fixtures, sensors with their own seeds, as-built draws,
# faults), placed by its base pose; the plant and gravity are this file's.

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
