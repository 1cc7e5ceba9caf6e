# Docking: the component's two locating pins enter the chamfered
# bushings of the mating fixture, and the platform feels it.
# `spft simulate diagrams/docking.yaml`; `spft experiment docking` runs a grid
# of misalignments over it. Laid over alignment.yaml (`base:`): only what
# docking changes is named here. SI units: m, rad, N, N·m, s.
base: alignment.yaml

station:
  payloads: [off_axis_component]
  # The pins on the component and the bushings beside the platform (contact in the plant).
  mating: mating_fixture.yaml

# The docking starts where the operator has brought the component: at the
# entry, misaligned; the calibration run (as in alignment.yaml) ends there.
docking_operator:
  push_force: 80.0              # leans on the handle along the insertion axis
  ramp_time: 0.3
  tremor_force: 1.0
  standoff: 0.002               # pin tips 2 mm before the chamfers
  lateral_misalignment: 0.002   # 2 mm across the axis, in a seeded direction
  angular_misalignment: 0.0035  # 0.2 deg about a seeded axis across it
  roll_misalignment: 0.0
  seed: 1
  seat_tolerance: 2.0e-4

# The docking law (spft_drake.core.docking; docs/docking.md). Its other
# numbers (speeds, gains, thresholds, the jam's) are the dataclass's
# defaults, measured on this station and fixture.
docking:
  enabled: true
  contact_force_limit: 150.0     # N on the parts: backs off past it
  contact_force_target: 60.0     # N: the insertion regulates the contact to it

operator:
  start_delay: 0.5

max_alignment_time: 60.0
hold_after_aligned: 0.5

# The fault monitor's gross limits stay above what docking may load the parts
# with: the contact limit at the pins (about 0.75 m from o1: 113 N·m) plus the
# push on the handle (80 N at 0.35 m: 28 N·m). 8 x 25 N·m = 200 N·m.
fault_monitor:
  torque_limit_factor: 8.0

