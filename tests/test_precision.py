"""Section-3 precision figures on small hand-computed examples."""

import math

import numpy as np
import pytest

from spft_drake.core.precision import precision


def test_symmetric_pair_by_hand():
    # F1 = [1, 0, 10], F2 = [-1, 0, 10]: mean [0, 0, 10] on the expected axis.
    W = np.array([[1.0, 0, 10, 1, 2, 3], [-1.0, 0, 10, 3, 2, 1]])
    r = precision(W, [0, 0, 10, 1, 2, 3])
    assert r.A_FD == pytest.approx(0.0, abs=1e-15)
    assert r.A_FM == pytest.approx(0.0, abs=1e-15)
    assert (r.A_MX, r.A_MY, r.A_MZ) == pytest.approx((1.0, 0.0, -1.0))
    # Each measurement is atan(1/10) off the mean direction.
    assert r.R_FD_mean == pytest.approx(math.atan(0.1))
    assert r.S_FD == pytest.approx(0.0, abs=1e-15)
    # |F_j| - |F̄| = sqrt(101) - 10 for both; n - 1 = 1.
    assert r.S_FM == pytest.approx(math.sqrt(2) * (math.sqrt(101) - 10))
    assert (r.S_MX, r.S_MY, r.S_MZ) == pytest.approx((math.sqrt(2), 0.0, math.sqrt(2)))
    assert r.R_FM == pytest.approx(3 * r.S_FM)
    assert r.R_M == pytest.approx((3 * math.sqrt(2), 0.0, 3 * math.sqrt(2)))


def test_tilted_mean_by_hand():
    # Mean force [1, 0, 1] against an expected [0, 0, 1]: 45 deg off, and
    # sqrt(2) - 1 too long. Directions spread by +-atan(1/2)... about the mean.
    W = np.array([[1.0, 1, 1, 0, 0, 0], [1.0, -1, 1, 0, 0, 0], [1.0, 0, 1, 0, 0, 0]])
    r = precision(W, [0, 0, 1, 0, 0, 0])
    assert r.A_FD == pytest.approx(math.pi / 4)
    assert r.A_FM == pytest.approx(math.sqrt(2) - 1)
    # [1, +-1, 1] make an angle acos(2 / (sqrt(3) sqrt(2))) with [1, 0, 1]; the third 0.
    t = math.acos(2 / math.sqrt(6))
    assert r.R_FD_mean == pytest.approx(2 * t / 3)
    assert r.S_FD == pytest.approx(np.std([t, t, 0.0], ddof=1))
    assert r.R_FD == pytest.approx(2 * t / 3 + 3 * np.std([t, t, 0.0], ddof=1))
    dev = np.array([math.sqrt(3), math.sqrt(3), math.sqrt(2)]) - math.sqrt(2)
    assert r.S_FM == pytest.approx(math.sqrt(np.sum(dev**2) / 2))


def test_zero_expected_force_leaves_direction_undefined():
    W = np.array([[1.0, 0, 0, 0, 0, 0], [2.0, 0, 0, 0, 0, 0]])
    r = precision(W, np.zeros(6))
    assert math.isnan(r.A_FD)
    assert r.A_FM == pytest.approx(1.5)


def test_table_in_paper_units_scales_torques_only():
    W = np.array([[0.0, 0, -150, 26.0, 45.0, 0], [0.0, 0, -150, 26.5, 46.0, 0]])
    r = precision(W, [0, 0, -150, 26.2788, 45.4311, 0])
    si = "\n".join(r.table_lines())
    paper = "\n".join(r.table_lines(paper_units=True))
    assert f"{(26.25 - 26.2788) * 1e3:12.4f} N·mm" in paper
    assert f"{(26.25 - 26.2788):12.4f} N·m" in si
    assert r.to_dict()["R_MX"] == pytest.approx(3 * np.std([26.0, 26.5], ddof=1))


@pytest.mark.parametrize("W", [np.zeros((1, 6)), np.zeros((3, 5)), np.array([[np.nan] * 6, [0.0] * 6])])
def test_bad_input_raises(W):
    with pytest.raises(ValueError):
        precision(W, np.zeros(6))
