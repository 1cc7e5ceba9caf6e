# The reference Stewart platform: the one source of truth for its geometry and
# masses. The numeric core (spft_drake.core.geometry) and the multibody model
# read this file. SI units unless a key says otherwise (`_deg`).
#
# Frames (docs/method.md, section Frames and pose): base frame B at the centre of the base's top
# surface, z up; platform frame P at the centre of the moving platform's
# bottom surface. The pose q = [x, y, z, alpha, beta, gamma] is that of P in B,
# R = Rz(alpha) Ry(beta) Rx(gamma). The paper's pose {0, 0, 0, 0, 0, 0} is the
# home pose below.
#
# Layout (fits the paper's 1.5 m x 1.5 m x 1 m envelope): base joints on a
# 0.65 m radius in pairs 20 deg apart centred at 0/120/240 deg; platform
# joints on a 0.45 m radius in pairs centred at 60/180/300 deg. Leg i joins
# base joint i to platform joint i; each base pair splits to the two
# neighbouring platform pairs. cond(G) is 3.47-4.07 over the workspace.
# Replace these with your machine's measured joint centres.
name: reference_platform

# A_i: centre of platform joint i, in P (m).
platform_joints:
  - [0.289254424359, -0.344719999404, 0.0]
  - [0.289254424359, 0.344719999404, 0.0]
  - [0.153909064497, 0.422861679354, 0.0]
  - [-0.443163488855, 0.078141679950, 0.0]
  - [-0.443163488855, -0.078141679950, 0.0]
  - [0.153909064497, -0.422861679354, 0.0]

# B_i: centre of base joint i, in B (m).
base_joints:
  - [0.640125039458, -0.112871315484, 0.0]
  - [0.640125039458, 0.112871315484, 0.0]
  - [-0.222313093162, 0.610800203511, 0.0]
  - [-0.417811946296, 0.497928888027, 0.0]
  - [-0.417811946296, -0.497928888027, 0.0]
  - [-0.222313093162, -0.610800203511, 0.0]

# Height of P above B at the home pose (m); home = [0, 0, nominal_height, 0, 0, 0].
nominal_height: 0.70

# Workspace about the home pose (paper, Table 1): +-50 mm, +-5 deg.
workspace:
  translation: [0.05, 0.05, 0.05]
  rotation_deg: [5.0, 5.0, 5.0]

# Limb length limits (m), joint centre to joint centre. The workspace needs
# 0.674-0.965 m; the stroke leaves a margin on both sides.
stroke:
  min_length: 0.65
  max_length: 0.99

# Masses (kg) and barycentres (m). The moving rigid system weighs 773.16 N
# without assembly fixtures and 1912.09 N with them (paper, section 4.2),
# taken here at g = 9.81 m/s^2.
gravity: 9.81
platform:
  mass: 78.8135
  barycenter: [0.0, 0.0, 0.06]
fixtures:
  mass: 116.0989
  barycenter: [0.035, -0.02, 0.28]
# Each leg: a lower cylinder on the base joint and a piston rod on the
# platform joint; the estimator is not told these masses.
legs:
  cylinder_mass: 10.0
  cylinder_barycenter_from_base: 0.22
  rod_mass: 4.0
  rod_barycenter_from_platform: 0.18

# What each limb's hardware is rated for (N); the fault monitor's limits start
# here (spft_drake.core.fault_monitor). A load cell reads at most
# +-load_cell_range; limb_force is the limb's rated axial force (the rated
# 800 kg load over six legs, about 1.3 kN each, with margin for off-axis loads).
ratings:
  load_cell_range: 2.0e+4
  limb_force: 5.0e+3
