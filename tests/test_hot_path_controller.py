"""The alignment controller's per-step fast paths against the functions they stand for, double for double."""

from spft_drake.core.admittance import AdmittanceConfig, AdmittanceStepper
from spft_drake.core.kinematics import inverse_kinematics, rotation_matrix


def test_stepper_lengths_are_inverse_kinematics_bit_for_bit(geometry, rng):
    stepper = AdmittanceStepper(geometry, 0.005, AdmittanceConfig())
    lo, hi = geometry.pose_bounds()
    poses = rng.uniform(lo, hi, size=(2000, 6))
    poses[::4, 3:] = 0.0  # the set-point seldom turns: the kept rotation products
    poses[1::4, 3:] = -0.0
    for q in poses:
        assert stepper._lengths(q.tolist()) == inverse_kinematics(geometry, q).tolist()


def test_stepper_centre_is_rotation_times_centre_bit_for_bit(geometry, rng):
    stepper = AdmittanceStepper(geometry, 0.005, AdmittanceConfig())
    for angles, centre in zip(rng.normal(size=(500, 3)) * 0.05, rng.normal(size=(500, 3)) * 0.3, strict=True):
        a, b, c = angles.tolist()
        expected = (rotation_matrix(angles) @ centre).tolist()
        assert list(stepper._centre_in_b(a, b, c, centre.tolist())) == expected
