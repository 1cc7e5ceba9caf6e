"""The paper's measured numbers, for side-by-side comparison (SI units).

Wen et al. 2016, "Algorithm and experiments of six-dimensional force/torque dynamic
measurements based on a Stewart platform", Chinese Journal of Aeronautics.
These are what the real machine gave, quoted, never used to drive the
simulation; reports convert them to the paper's units (N·mm, mm, deg).
"""

import math

#: Section 4.1, Tables 2 and 3: 15 kg at [302.874, -175.192, 89.64] mm in P,
#: pose zero, g = 10 m/s^2, 1000 measurements after the n = 18 calibration.
KNOWN_LOAD = {
    "mass": 15.0,
    "point": (0.302874, -0.175192, 0.08964),
    "gravity": 10.0,
    "samples": 1000,
    "expected_wrench": (0.0, 0.0, -150.0, 26.2788, 45.4311, 0.0),
    "table2": {"A_FD": 0.003, "A_FM": 0.329, "A_MX": 9.689e-3, "A_MY": -93.488e-3, "A_MZ": -94.210e-3},
    "table3": {"R_FD_mean": 0.107, "S_FD": 0.048, "S_FM": 13.668, "S_MX": 3.2556, "S_MY": 3.305, "S_MZ": 3.7427},
    "second_set": "all 1000 further measurements within the scopes of Tables 2 and 3",
}

#: Section 2.3.2, Fig. 6: n = 3 ... 24 Monte Carlo poses, 200 samples each,
#: 50 validation poses, 3 sigma of each compensated component.
POSE_COUNT = {
    "min_poses": 3,
    "max_poses": 24,
    "samples_per_pose": 200,
    "validation_poses": 50,
    "chosen_n": 18,
    "finding": (
        "torque fluctuations fall as n grows, sharply from n = 3 to n = 6 (M_x, M_y); force fluctuations"
        " vary with n within a small range; n = 18 chosen for a stable and efficient compensation"
    ),
}

#: Section 4.2, Figs. 9 and 11: single-degree-of-freedom sweeps, 500
#: measurements per pose, unloaded, compensated with the n = 18 model.
PRECISION_MAP = {
    "without_fixtures": {
        "weight": 773.16,
        "translation_range": 0.04,
        "rotation_range": math.radians(5.0),
        "typical_A_FM": (30.0, 35.0),
        "worst": [("x", -0.04, 60.0), ("alpha", math.radians(-5.0), 65.0)],
        "direction": "force errors all point towards -x and -y",
        "torque": "torque accuracy good (small deviations) for translations and rotations; no figure quoted",
    },
    "with_fixtures": {
        "weight": 1912.09,
        "translation_range": 0.03,
        "rotation_range": math.radians(3.0),
        "typical_A_FM": (30.0, 55.0),
        # The paper writes y = -15 mm, a pose its 10 mm steps do not visit.
        "worst": [("y", -0.015, 80.0), ("alpha", math.radians(-3.0), 65.0)],
        "direction": "force errors all point towards -x and -y",
        "torque": "torque accuracy good (small deviations); no figure quoted",
    },
}
