# Numbers only the multibody model needs (spft_drake.multibody.model_data) for
# the compact hexapod, models/examples/compact_hexapod.yaml (its `multibody`
# key names this file). The layout is that of models/multibody.yaml; shapes
# are scaled to the smaller machine (joint circles 0.40 m / 0.26 m, home
# height 0.48 m, stroke 0.425-0.663 m). Joint centres, nominal height,
# stroke and all masses and barycentres come from compact_hexapod.yaml. SI
# units.

# Legs: a lower cylinder hung on a universal joint at B_i, a piston rod ending
# at the ball joint A_i. The cylinder is shorter than the shortest limb
# (0.425 m) and cylinder + rod cover the longest (0.663 m) with 57 mm of
# overlap. The two legs of a platform pair are 63.4 mm apart, axis to axis,
# at their platform joints: the cylinders' 50 mm diameter leaves them clear
# (`spft platform check`).
leg:
  cylinder_length: 0.38
  cylinder_radius: 0.025
  rod_length: 0.34
  rod_radius: 0.011
  # In-plant PD on each prismatic joint, as the reference platform's (docs/drake.md, section The plant).
  kp: 2.0e+7
  kd: 4.0e+4
  # Actuator force limit (N), as the reference platform's.
  effort_limit: 2.0e+4

# Visual shapes (m) and the inertia shape of the moving platform (a solid
# disc of this radius and thickness, its mass and barycentre from
# compact_hexapod.yaml). The platform disc is 29.64 mm thick, so its top face
# (z = 0.02964 m in P) is where both payload boxes below stand.
base:
  radius: 0.47
  thickness: 0.04
platform:
  radius: 0.30
  thickness: 0.02964
# Assembly fixtures: a solid box about their barycentre (mass and barycentre
# from compact_hexapod.yaml), within the platform disc's outline.
fixtures:
  size: [0.36, 0.30, 0.24]

# Payloads a scenario may weld to the platform (mass kg, barycenter m in P,
# solid-box size m): the same names, masses and barycentres as
# models/multibody.yaml, so experiments expect the same wrenches.
payloads:
  known_load_15kg:
    # The paper's 4.1 known load: 15 kg at [302.874, -175.192, 89.64] mm in P.
    # Its box's bottom (z = 0.02964 m) is level with the platform's top face,
    # but the point lies 0.35 m off axis, beyond this 0.30 m disc's edge: the
    # load hangs on a bracket there.
    mass: 15.0
    barycenter: [0.302874, -0.175192, 0.08964]
    size: [0.12, 0.12, 0.12]
  off_axis_component:
    # A box standing on the platform's top face (z = 0.02964 m in P), its
    # footprint inside the 0.30 m disc (farthest corner 0.272 m off axis).
    mass: 120.0
    barycenter: [0.12, 0.08, 0.45]
    size: [0.2, 0.16, 0.84072]
