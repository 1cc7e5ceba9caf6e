# The design parameters of the reference platform (models/reference_platform.yaml):
# the defaults of `spft platform new` (spft_drake.core.platform_design.PlatformDesign).
# SI units; angles in degrees where a key says `_deg`. With `--stroke 0.65 0.99`
# they reproduce models/reference_platform.yaml exactly (tests/test_platform_tools.py).
name: reference_platform
base_radius: 0.65
platform_radius: 0.45
base_half_spacing_deg: 10.0
platform_half_spacing_deg: 10.0
home_height: 0.70
workspace_translation: [0.05, 0.05, 0.05]
workspace_rotation_deg: [5.0, 5.0, 5.0]
gravity: 9.81
platform_mass: 78.8135
platform_barycenter: [0.0, 0.0, 0.06]
fixtures_mass: 116.0989
fixtures_barycenter: [0.035, -0.02, 0.28]
cylinder_mass: 10.0
cylinder_barycenter_from_base: 0.22
rod_mass: 4.0
rod_barycenter_from_platform: 0.18
