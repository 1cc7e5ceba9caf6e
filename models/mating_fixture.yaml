# A mating fixture for docking: two locating pins on the component,
# two chamfered bushings in a fixed structure beside the platform. SI units.
# The pins are given in the platform frame P; the bushings are placed where
# the pins are when P is at the seated pose (home + seated_pose_offset),
# inserted seat_depth past the bushing entries. Loaded by
# spft_drake/multibody/mating.py (MatingFixture); a station scenario mounts it
# with `mating: models/mating_fixture.yaml`.

# Pins: capsules (a hemispherical tip) standing on the component's +x face
# (the off_axis_component box spans x in [-0.28, 0.52] m in P).
pin_radius: 0.008
pin_length: 0.04               # root to tip, the tip's hemisphere included
pins:                          # each pin's root, in P
  - [0.52, -0.04, 0.45]
  - [0.52, 0.20, 0.45]
insertion_axis: [1.0, 0.0, 0.0]  # in P, from root to tip

# Bushings: a bore of radius pin_radius + radial_clearance, bushing_depth
# long, behind a 45-degree chamfer `chamfer` wide; each built from
# `segments` boxes (flat faces tangent to the bore) and as many tilted ones
# for the chamfer.
radial_clearance: 7.5e-5
bushing_depth: 0.03
chamfer: 0.004
segments: 12
wall_thickness: 0.01

# Where the bushings are: P at the seated pose, minus home (m, rad).
seated_pose_offset: [0.02, 0.0, 0.0, 0.0, 0.0, 0.0]
seat_depth: 0.025              # pin inserted this far past the entry there

# Point contact in the discrete SAP plant (pins on bushings only).
# The bushings sit in compliant (floating) mounts, as docking fixtures for
# large components do: 2 MN/m, 75 um at 150 N. With the legs in series the
# pins then see about 1.8 MN/m, so at the docking's 2 mm/s a first touch
# builds 3.6 N per millisecond, which the 200 Hz docking law can catch
# (a bare steel bushing, about 10 MN/m here, builds 14 N/ms).
contact:
  point_stiffness: 2.0e+6      # N/m
  hunt_crossley_dissipation: 5.0
  relaxation_time: 0.002       # s, SAP's dissipation
  friction: 0.3
