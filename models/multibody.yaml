# Numbers only the multibody model needs (spft_drake.multibody.model_data).
# Joint centres, nominal height, stroke and all masses and barycentres come
# from reference_platform.yaml; this file adds shapes (visual geometry and the
# inertias derived from it), the leg actuators, and payloads. SI units.
#
# `python -m spft_drake.multibody.sdf_model` regenerates the SDFormat files in
# models/ from the two files; a test fails when they disagree.

# Legs: a lower cylinder hung on a universal joint at B_i, a piston rod ending
# at the ball joint A_i. Inertias are those of solid cylinders of these
# lengths and radii about their barycentres (set in reference_platform.yaml).
leg:
  cylinder_length: 0.55
  cylinder_radius: 0.045
  rod_length: 0.50
  rod_radius: 0.02
  # In-plant PD on each prismatic joint (implicit in SAP; docs/drake.md, section The plant).
  # Static sag per leg: |actuator force| / kp, about 16 um at 330 N.
  kp: 2.0e+7
  kd: 4.0e+4
  # Actuator force limit (N): the rated 800 kg load over six legs, with a
  # factor of about 2.5 for off-axis loads and tilt.
  effort_limit: 2.0e+4

# Visual shapes (m) and the inertia shape of the moving platform (a solid
# disc of this radius and thickness, its mass and barycentre from
# reference_platform.yaml).
base:
  radius: 0.75
  thickness: 0.06
platform:
  radius: 0.50
  thickness: 0.08
# Assembly fixtures: a solid box about their barycentre (mass and barycentre
# from reference_platform.yaml): moving rigid system 1912.09 N with them.
fixtures:
  size: [0.6, 0.5, 0.35]

# Payloads a scenario may weld to the platform (mass kg, barycenter m in P,
# solid-box size m). Off-axis on purpose: the barycentre is not on z.
payloads:
  known_load_15kg:
    # The paper's 4.1 known load: 15 kg at [302.874, -175.192, 89.64] mm in P.
    mass: 15.0
    barycenter: [0.302874, -0.175192, 0.08964]
    size: [0.12, 0.12, 0.12]
  off_axis_component:
    # A box standing on the platform's top face (z = 0.08 m in P).
    mass: 120.0
    barycenter: [0.12, 0.08, 0.45]
    size: [0.8, 0.4, 0.74]
