"""Gravity model: identification from unloaded poses, compensation, calibration files."""

import numpy as np
import pytest

from spft_drake.core.gravity import (
    GravityModel,
    gravity_direction,
    identify_gravity,
    load_calibration,
    save_calibration,
)
from spft_drake.core.kinematics import rotation_matrix
from spft_drake.core.wrench import wrench_of_force_at_point
from spft_drake.errors import SpftInputError

SIGMA_F, SIGMA_M = 2.0, 0.5  # N, N·m: synthetic noise on each wrench component


@pytest.fixture(scope="module")
def truth(geometry):
    m = geometry.platform.mass + geometry.fixtures.mass
    C = (
        geometry.platform.mass * geometry.platform.barycenter + geometry.fixtures.mass * geometry.fixtures.barycenter
    ) / m
    return GravityModel(weight=m * geometry.gravity, barycenter=C)


def _noisy(truth, poses, rng):
    W = truth.wrench(poses)
    return W + np.hstack([rng.normal(0, SIGMA_F, (len(poses), 3)), rng.normal(0, SIGMA_M, (len(poses), 3))])


def test_gravity_wrench_is_a_weight_at_the_barycenter(geometry, truth, rng):
    # Independent of eq. 16: rotate the world's weight into P and move it to o1.
    for q in geometry.sample_workspace(10, rng):
        F_P = rotation_matrix(q[3:]).T @ np.array([0.0, 0.0, -truth.weight])
        np.testing.assert_allclose(truth.wrench(q), wrench_of_force_at_point(F_P, truth.barycenter), atol=1e-9)
    np.testing.assert_allclose(gravity_direction(geometry.home_pose), [0, 0, -1], atol=1e-15)


def test_identification_is_exact_without_noise(geometry, truth, rng):
    poses = geometry.sample_workspace(18, rng)
    ident = identify_gravity(poses, truth.wrench(poses))
    assert abs(ident.model.weight - truth.weight) < 1e-8
    np.testing.assert_allclose(ident.model.barycenter, truth.barycenter, atol=1e-10)
    assert ident.residual_rms_force < 1e-8 and ident.residual_rms_torque < 1e-8


def test_identification_with_noise_within_reported_standard_errors(geometry, truth, rng):
    poses = geometry.sample_workspace(18, rng)
    ident = identify_gravity(poses, _noisy(truth, poses, rng))
    assert abs(ident.model.weight - truth.weight) < 4 * ident.weight_std
    assert np.all(np.abs(ident.model.barycenter - truth.barycenter) < 4 * ident.barycenter_std)
    # The weight is averaged over 3n force components.
    assert ident.weight_std == pytest.approx(SIGMA_F / np.sqrt(18), rel=0.5)


def test_reported_standard_errors_are_honest(geometry, truth):
    # Monte Carlo: the scatter of the estimates over many noise draws must
    # match the standard errors the identification reports.
    rng = np.random.default_rng(7)
    poses = geometry.sample_workspace(18, rng)
    est, reported = [], []
    for _ in range(400):
        ident = identify_gravity(poses, _noisy(truth, poses, rng))
        est.append(np.r_[ident.model.weight, ident.model.barycenter])
        reported.append(np.r_[ident.weight_std, ident.barycenter_std])
    empirical = np.std(est, axis=0, ddof=1)
    np.testing.assert_allclose(np.mean(reported, axis=0), empirical, rtol=0.15)
    # And the estimates are unbiased: the mean of 400 is within 4 of its own standard errors.
    bias = np.abs(np.mean(est, axis=0) - np.r_[truth.weight, truth.barycenter])
    assert np.all(bias < 4 * empirical / np.sqrt(400))


def test_barycenter_height_is_the_weakest_parameter(geometry, truth, rng):
    # With tilts of +-5 deg only the small tilt components of S_G see C_z.
    poses = geometry.sample_workspace(18, rng)
    ident = identify_gravity(poses, _noisy(truth, poses, rng))
    sx, sy, sz = ident.barycenter_std
    assert sz > 5 * max(sx, sy)
    assert any("C_z is the least determined" in line for line in ident.summary_lines())


def test_compensation_removes_gravity_and_keeps_the_external_load(geometry, truth, rng):
    q = geometry.sample_workspace(1, rng)[0]
    external = wrench_of_force_at_point([10.0, -20.0, -150.0], [0.3, -0.17, 0.09])
    np.testing.assert_allclose(truth.compensate(q, truth.wrench(q) + external), external, atol=1e-9)


def test_identification_rejects_too_few_or_untilted_poses(geometry, truth):
    poses = np.tile(geometry.home_pose, (2, 1))
    with pytest.raises(ValueError, match="at least 3"):
        identify_gravity(poses, truth.wrench(poses))
    # Translations alone never change S_G: the barycenter is undetermined.
    poses = np.tile(geometry.home_pose, (6, 1))
    poses[:, 0] += np.linspace(-0.04, 0.04, 6)
    with pytest.raises(ValueError, match="different tilts"):
        identify_gravity(poses, truth.wrench(poses))


def test_calibration_file_round_trip(tmp_path, geometry, truth, rng):
    poses = geometry.sample_workspace(18, rng)
    ident = identify_gravity(poses, _noisy(truth, poses, rng))
    path = tmp_path / "cal.yaml"
    save_calibration(path, ident)
    loaded = load_calibration(path)
    assert loaded.weight == ident.model.weight
    np.testing.assert_array_equal(loaded.barycenter, ident.model.barycenter)
    assert "standard_errors" in path.read_text()


@pytest.mark.parametrize(
    "text, field, message",
    [
        ("weight: [1, 2\n", None, ""),  # not YAML
        ("- 1\n- 2\n", None, "expected a mapping with 'model', 'weight' and 'barycenter'"),
        ("barycenter: [0, 0, 0]\n", "weight", "missing"),
        ("weight: -5\nbarycenter: [0, 0, 0]\n", "weight", "outside the accepted range"),
        ("weight: .nan\nbarycenter: [0, 0, 0]\n", "weight", "outside the accepted range"),
        ("weight: 700\n", "barycenter", "missing"),
        ("weight: 700\nbarycenter: [0, 0]\n", "barycenter", r"expected 3 finite numbers in \[-100, 100\] m"),
        ("weight: 700\nbarycenter: [0, a, 0]\n", "barycenter", r"expected 3 numbers \(m\), got \[0, 'a', 0\]"),
        (
            "model: magic\nweight: 700\nbarycenter: [0, 0, 0]\n",
            "model",
            "unknown model 'magic'; accepted: paper, extended",
        ),
    ],
)
def test_bad_calibration_files_name_file_and_field(tmp_path, text, field, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(SpftInputError, match=message or None) as e:
        load_calibration(path)
    assert str(path) in str(e.value)
    assert e.value.field == field
    if message in ("missing", "expected a mapping with 'model', 'weight' and 'barycenter'"):
        assert e.value.detail == message


def test_standard_errors_stay_honest_with_load_cell_noise_through_G(geometry, truth):
    # Realistic noise: independent load-cell noise mapped through G, which
    # makes the six wrench components' noise unequal (Fz ~2x Fx, Fy) and
    # correlated. The z-scores of the estimates must still be ~N(0, 1).
    from spft_drake.core.wrench import screw_matrix

    rng = np.random.default_rng(11)
    poses = geometry.sample_workspace(18, rng)
    G = screw_matrix(geometry, poses)
    z = []
    for _ in range(400):
        noise = np.einsum("nij,nj->ni", G, rng.normal(0, 5.0, (18, 6)))
        ident = identify_gravity(poses, truth.wrench(poses) + noise)
        est = np.r_[ident.model.weight, ident.model.barycenter]
        z.append((est - np.r_[truth.weight, truth.barycenter]) / np.r_[ident.weight_std, ident.barycenter_std])
    z_std = np.std(z, axis=0, ddof=1)
    assert np.all((z_std > 0.8) & (z_std < 1.25)), z_std


# --------------------------------------------------------------------------- the parts, one by one


def test_the_batch_weight_wrench_is_the_one_pose_formula(geometry, truth, rng):
    from spft_drake.core.gravity import weight_wrench

    poses = geometry.sample_workspace(7, rng)
    batch = weight_wrench(truth.weight, truth.barycenter, poses)
    assert batch.shape == (7, 6)
    for k, q in enumerate(poses):
        np.testing.assert_allclose(batch[k], weight_wrench(truth.weight, truth.barycenter, q), rtol=1e-14, atol=1e-12)
        F_P = rotation_matrix(q[3:]).T @ [0.0, 0.0, -truth.weight]
        np.testing.assert_allclose(batch[k], wrench_of_force_at_point(F_P, truth.barycenter), atol=1e-9)


def test_the_design_matrix_is_the_weight_and_its_moment(rng):
    from spft_drake.core.gravity import design_matrix

    S = rng.normal(size=(5, 3))
    x = rng.normal(size=4)
    rows = design_matrix(S) @ x
    np.testing.assert_allclose(rows[:, :3], x[0] * S, atol=1e-15)
    np.testing.assert_allclose(rows[:, 3:], np.cross(x[1:4], S), atol=1e-15)


def test_the_model_wrench_adds_the_extended_terms_only_when_there_are_any(geometry, truth, rng):
    from spft_drake.core import gravity_extended
    from spft_drake.core.gravity import model_wrench, weight_wrench

    q = geometry.sample_workspace(3, rng)
    paper = weight_wrench(truth.weight, truth.barycenter, q)
    np.testing.assert_array_equal(model_wrench(truth.weight, truth.barycenter, q), paper)
    zeros = model_wrench(truth.weight, truth.barycenter, q, leg_parameters=(0.0, 0.0), offsets=np.zeros(6))
    np.testing.assert_array_equal(zeros, paper)  # all-zero terms need no geometry
    offsets = np.array([0.0, 0.0, 0.0, 4.3, 0.0, 0.0])
    for legs, offs in (((0.0, 0.0), offsets), ((12.0, -3.0), None), ((12.0, -3.0), offsets)):
        got = model_wrench(truth.weight, truth.barycenter, q, geometry=geometry, leg_parameters=legs, offsets=offs)
        extra = gravity_extended.extended_wrench(geometry, q, legs, np.zeros(6) if offs is None else offs)
        np.testing.assert_allclose(got, paper + extra, atol=1e-12)
        assert np.abs(extra).max() > 1.0
        with pytest.raises(ValueError, match="^the extended gravity model's terms need the platform geometry$"):
            model_wrench(truth.weight, truth.barycenter, q, leg_parameters=legs, offsets=offs)


def test_a_gravity_model_checks_its_kind_and_terms(geometry, truth):
    with pytest.raises(ValueError, match="^unknown gravity model 'magic'; accepted: paper, extended$"):
        GravityModel(weight=1.0, barycenter=np.zeros(3), model="magic")
    with pytest.raises(ValueError, match="^an extended gravity model needs the platform geometry$"):
        GravityModel(weight=1.0, barycenter=np.zeros(3), model="extended")
    for legs, offsets in ((np.zeros(3), None), (None, np.zeros(5))):
        with pytest.raises(ValueError, match=r"leg_parameters must be \(2,\) and load_cell_offsets \(6,\)"):
            GravityModel(1.0, np.zeros(3), "extended", legs, offsets, geometry)
    bare = GravityModel(truth.weight, truth.barycenter, "extended", geometry=geometry)
    np.testing.assert_array_equal(bare.leg_parameters, np.zeros(2))
    np.testing.assert_array_equal(bare.load_cell_offsets, np.zeros(6))
    np.testing.assert_allclose(bare.wrench(geometry.home_pose), truth.wrench(geometry.home_pose), atol=1e-12)
    full = GravityModel(truth.weight, truth.barycenter, "extended", [1.5, -2.0], [1, 2, 3, 4, 5, 6], geometry)
    x = full.parameters()
    np.testing.assert_allclose(x[:4], np.r_[truth.weight, truth.weight * truth.barycenter], rtol=1e-15)
    np.testing.assert_array_equal(x[4:], [1.5, -2.0, 1, 2, 3, 4, 5, 6])
    assert full.leg_parameters.dtype == float and full.load_cell_offsets.dtype == float
    q = geometry.home_pose + np.array([0.01, 0, 0, 0.02, -0.03, 0.04])
    raw = full.wrench(q) + np.arange(6.0)
    np.testing.assert_allclose(full.compensate(q, raw), np.arange(6.0), atol=1e-9)


def _tilted(geometry, n, rng):
    return geometry.sample_workspace(n, rng)


def test_identification_refuses_bad_requests_and_data(geometry, truth, rng):
    poses = _tilted(geometry, 8, rng)
    W = truth.wrench(poses)
    with pytest.raises(ValueError, match="^unknown gravity model 'magic'; accepted: paper, extended$"):
        identify_gravity(poses, W, model="magic")
    with pytest.raises(ValueError, match="^the extended gravity model needs the platform geometry$"):
        identify_gravity(poses, W, model="extended")
    for p, w in ((poses[:, :5], W[:, :5]), (poses, W[:7]), (poses[0], W[0])):
        with pytest.raises(ValueError, match=r"must both be \(n, 6\)"):
            identify_gravity(p, w)
    bad = W.copy()
    bad[2, 4] = np.inf
    with pytest.raises(ValueError, match="^poses and wrenches must be finite$"):
        identify_gravity(poses, bad)
    with pytest.raises(ValueError, match="weight .* is not positive"):
        identify_gravity(poses, -W)
    # Three poses are enough for both models.
    assert identify_gravity(poses[:3], W[:3]).n_poses == 3


def test_the_tilt_spread_needed_is_the_stated_one(geometry, truth):
    from spft_drake.core.gravity import MIN_TILT_SPREAD

    def tilts(angle):
        poses = np.tile(geometry.home_pose, (4, 1))
        poses[:, 4] = [angle, -angle, angle, -angle]  # beta: S_G spreads by about |angle| RMS
        poses[:, 5] = [angle, angle, -angle, -angle]
        return poses

    # The RMS spread of these S_G is sqrt(2) |angle| (two axes): just over and just under the limit.
    ok = tilts(1.02 * MIN_TILT_SPREAD)
    assert identify_gravity(ok, truth.wrench(ok)).n_poses == 4
    low = tilts(0.98 * MIN_TILT_SPREAD)
    with pytest.raises(
        ValueError,
        match=r"^the poses do not determine the barycenter: use poses with different tilts \(their gravity directions spread by .* rad RMS, need 0.001\)$",
    ):
        identify_gravity(low, truth.wrench(low))


def test_the_fit_weighs_each_component_by_its_own_scatter(geometry, truth):
    # Fz (and Mx) twenty times noisier than the rest: the weighted fit's weight error is near what the
    # quiet components alone give, far below an unweighted fit's.
    rng = np.random.default_rng(21)
    poses = _tilted(geometry, 30, rng)
    sigma = np.array([1.0, 1.0, 20.0, 20.0, 0.2, 0.2])
    errors = []
    for _ in range(60):
        ident = identify_gravity(poses, truth.wrench(poses) + rng.normal(size=(30, 6)) * sigma)
        errors.append(ident.model.weight - truth.weight)
        assert ident.weight_std < 5.0
    # S_G is near -z, so Fz carries the weight: weighted, Fx, Fy still see it through the tilts; the scatter
    # matches the standard error the fit reports.
    assert np.std(errors) == pytest.approx(ident.weight_std, rel=0.35)


def test_the_prediction_error_is_the_scatter_of_the_predicted_wrench(geometry, truth):
    # Monte Carlo: the spread, over noise draws, of the model's unloaded wrench at the workspace corners
    # matches the standard error the fit reports for its worst pose.
    rng = np.random.default_rng(22)
    poses = _tilted(geometry, 18, rng)
    lo, hi = geometry.pose_bounds()
    corners = np.array([[(lo, hi)[(c >> j) & 1][j] for j in range(6)] for c in range(64)])
    predicted, reported = [], []
    for _ in range(300):
        ident = identify_gravity(poses, _noisy(truth, poses, rng), geometry=geometry)
        predicted.append(ident.model.wrench(corners))
        reported.append(ident.prediction_std)
    scatter = np.std(predicted, axis=0)  # (64, 6)
    force_worst = np.sqrt(np.sum(scatter[:, :3] ** 2, axis=1)).max()
    torque_worst = scatter[:, 3:].max()
    reported = np.mean(reported, axis=0)
    assert reported[0] == pytest.approx(force_worst, rel=0.1)
    assert reported[1] == pytest.approx(torque_worst, rel=0.1)
    # Without a geometry only the calibration poses are checked.
    alone = identify_gravity(poses, truth.wrench(poses) + rng.normal(size=(18, 6)))
    assert np.all(np.isfinite(alone.prediction_std))


def test_the_identification_reports_its_residuals(geometry, truth, rng):
    poses = _tilted(geometry, 12, rng)
    W = _noisy(truth, poses, rng)
    ident = identify_gravity(poses, W)
    np.testing.assert_allclose(ident.residuals, W - ident.model.wrench(poses), atol=1e-12)
    assert ident.residual_rms_force == pytest.approx(np.sqrt(np.mean(ident.residuals[:, :3] ** 2)), rel=1e-12)
    assert ident.residual_rms_torque == pytest.approx(np.sqrt(np.mean(ident.residuals[:, 3:] ** 2)), rel=1e-12)
    assert ident.parameter_names == ("weight", "m_x", "m_y", "m_z")
    np.testing.assert_allclose(ident.parameters, ident.model.parameters()[:4], rtol=1e-12)
    assert ident.parameter_std[0] == ident.weight_std
    assert 1.0 <= ident.condition_number < 1e8 and ident.collinear == ()


def test_the_summary_and_the_record_say_what_was_found(geometry, truth, rng):
    poses = _tilted(geometry, 12, rng)
    ident = identify_gravity(poses, _noisy(truth, poses, rng), geometry=geometry)
    lines = ident.summary_lines()
    assert lines[0] == "gravity model (paper) from 12 poses"
    assert f"{ident.model.weight:12.3f} N" in lines[1] and f"{ident.weight_std:.3g} N" in lines[1]
    for k, axis in enumerate("xyz"):
        C, sC = ident.model.barycenter[k], ident.barycenter_std[k]
        assert lines[2 + k] == f"  C_{axis} = {C * 1e3:12.3f} mm   +- {sC * 1e3:.3g} mm"
    force, torque = ident.prediction_std
    assert lines[-1] == (
        f"  predicted unloaded wrench over the workspace: +- {force:.3g} N, +- {torque:.3g} N·m (1 sigma, worst pose)"
    )
    assert any(f"force {ident.residual_rms_force:.3g} N" in line for line in lines)
    assert any(f"+- {ident.prediction_std[0]:.3g} N" in line for line in lines)
    record = ident.to_dict()
    assert record["model"] == "paper" and record["weight"] == ident.model.weight
    assert record["barycenter"] == ident.model.barycenter.tolist()
    info = record["identification"]
    assert info["n_poses"] == 12 and info["condition_number"] == ident.condition_number
    assert info["standard_errors"] == {"weight": ident.weight_std, "barycenter": ident.barycenter_std.tolist()}
    assert info["residual_rms"] == {"force": ident.residual_rms_force, "torque": ident.residual_rms_torque}
    assert info["prediction_std"] == {"force": ident.prediction_std[0], "torque": ident.prediction_std[1]}
    assert "collinear" not in info and "leg_parameters" not in record


def test_the_extended_summary_and_record_carry_the_legs_and_offsets(geometry, truth, rng):
    from spft_drake.core.gravity import GravityIdentification

    poses = _tilted(geometry, 20, rng)
    model = GravityModel(truth.weight, truth.barycenter, "extended", [3.0, -1.5], [1, -2, 3, -4, 5, -6], geometry)
    ident = identify_gravity(
        poses, model.wrench(poses) + 1e-6 * rng.normal(size=(20, 6)), model="extended", geometry=geometry
    )
    lines = ident.summary_lines()
    p, sp = ident.parameters, ident.parameter_std
    assert f"  legs: p_c = {p[4]:.3f} N·m +- {sp[4]:.3g}, p_r = {p[5]:.3f} N +- {sp[5]:.3g}" in lines
    assert any(
        line.startswith("  load-cell offsets (N): ") and f"{p[11]:.2f} +- {sp[11]:.2g}" in line for line in lines
    )
    record = ident.to_dict()
    np.testing.assert_allclose(record["leg_parameters"], [3.0, -1.5], atol=0.05)
    np.testing.assert_allclose(record["load_cell_offsets"], [1, -2, 3, -4, 5, -6], atol=0.05)
    errors = record["identification"]["standard_errors"]
    assert errors["leg_parameters"] == sp[4:6].tolist() and errors["load_cell_offsets"] == sp[6:].tolist()
    # A collinear group and no prediction: what the record and the summary say then.
    lumped = GravityIdentification(
        model=ident.model,
        n_poses=20,
        weight_std=1.0,
        barycenter_std=np.array([1e-3, 2e-3, 8e-3]),
        residual_rms_force=0.1,
        residual_rms_torque=0.01,
        condition_number=10.0,
        residuals=ident.residuals,
        parameter_names=ident.parameter_names,
        parameters=p,
        parameter_std=sp,
        collinear=(("p_c", "o1"),),
    )
    assert lumped.to_dict()["identification"]["collinear"] == [["p_c", "o1"]]
    assert "prediction_std" not in lumped.to_dict()["identification"]
    text = "\n".join(lumped.summary_lines())
    assert (
        "  nearly collinear, not separated by these poses: p_c, o1 (lumped: their sum effect is fitted, each alone"
        " is uncertain)" in lumped.summary_lines()
    )
    assert "predicted unloaded" not in text
    assert "C_z is the least determined (8.0x the error of the best)" in text


def test_a_model_alone_saves_and_loads(tmp_path, geometry, truth):
    paper = tmp_path / "paper.yaml"
    save_calibration(paper, truth)
    text = paper.read_text()
    assert text.startswith("# spft_drake gravity calibration") and "identification" not in text
    loaded = load_calibration(paper)
    assert loaded.model == "paper" and loaded.weight == truth.weight
    np.testing.assert_array_equal(loaded.barycenter, truth.barycenter)
    model = GravityModel(truth.weight, truth.barycenter, "extended", [3.0, -1.5], [1, -2, 3, -4, 5, -6], geometry)
    extended = tmp_path / "extended.yaml"
    save_calibration(extended, model)
    again = load_calibration(extended, geometry)
    assert again.model == "extended" and again.geometry is geometry
    np.testing.assert_array_equal(again.leg_parameters, [3.0, -1.5])
    np.testing.assert_array_equal(again.load_cell_offsets, [1, -2, 3, -4, 5, -6])
    with pytest.raises(SpftInputError, match="needs the platform model") as e:
        load_calibration(extended)
    assert str(extended) in str(e.value)
    assert e.value.detail == "an extended gravity model needs the platform model to be read with"


@pytest.mark.parametrize(
    "weight, ok",
    [
        ("700", True),
        ("0.5", True),
        ("1.0e+7", True),
        ("1.00001e+7", False),
        ("true", False),
        ("'700'", False),
        ("0", False),
    ],
)
def test_the_weight_accepted_is_a_number_in_range(tmp_path, weight, ok):
    path = tmp_path / "w.yaml"
    path.write_text(f"weight: {weight}\nbarycenter: [0.1, -100.0, 100.0]\n")
    if ok:
        assert load_calibration(path).weight == float(yaml_number(weight))
    else:
        with pytest.raises(SpftInputError, match=r"outside the accepted range \(0, 1e7\] N") as e:
            load_calibration(path)
        assert e.value.field == "weight"


def yaml_number(text):
    import yaml

    return yaml.safe_load(text)


@pytest.mark.parametrize(
    "extra, field, message",
    [
        ("barycenter: [0, 0, 100.1]\n", "barycenter", r"3 finite numbers in \[-100, 100\] m"),
        ("barycenter: [0, 0, .inf]\n", "barycenter", "finite numbers"),
        (
            "leg_parameters: [1]\nload_cell_offsets: [0, 0, 0, 0, 0, 0]\n",
            "leg_parameters",
            r"expected 2 finite numbers in \[-1e\+06, 1e\+06\] N·m, N, got \[1\]",
        ),
        (
            "leg_parameters: [1, b]\nload_cell_offsets: [0, 0, 0, 0, 0, 0]\n",
            "leg_parameters",
            r"expected 2 numbers \(N·m, N\)",
        ),
        ("leg_parameters: [1, 2]\n", "load_cell_offsets", "missing"),
        (
            "leg_parameters: [1, 2]\nload_cell_offsets: [0, 0, 0, 0, 0, 2.0e6]\n",
            "load_cell_offsets",
            r"expected 6 finite numbers in \[-1e\+06, 1e\+06\] N, got",
        ),
    ],
)
def test_bad_extended_calibration_files_name_the_field(tmp_path, geometry, extra, field, message):
    path = tmp_path / "bad.yaml"
    body = "model: extended\nweight: 700\n" + ("" if extra.startswith("barycenter") else "barycenter: [0, 0, 0]\n")
    path.write_text(body + extra)
    with pytest.raises(SpftInputError, match=message) as e:
        load_calibration(path, geometry)
    assert e.value.field == field and str(path) in str(e.value)
    if message == "missing":
        assert e.value.detail == "missing"


def test_a_light_component_is_identified(geometry, rng):
    # Half a newton: a weight is positive, not more than a newton.
    light = GravityModel(weight=0.5, barycenter=np.array([0.01, -0.02, 0.05]))
    poses = geometry.sample_workspace(12, rng)
    assert identify_gravity(poses, light.wrench(poses)).model.weight == pytest.approx(0.5, rel=1e-9)


def test_tilts_about_one_axis_determine_the_barycenter(geometry, truth):
    # gamma alone varies, by +-1.7 deg: the gravity directions spread along one line (their spread across
    # it is of second order), which is enough.
    poses = np.tile(geometry.home_pose, (7, 1))
    poses[:, 5] = np.linspace(-0.03, 0.03, 7)
    ident = identify_gravity(poses, truth.wrench(poses))
    np.testing.assert_allclose(ident.model.barycenter, truth.barycenter, atol=1e-9)


def test_the_condition_number_is_that_of_the_column_normalised_design(geometry, truth, rng):
    # Noiseless data: every component's weight is the floor, so the weighted design is the design.
    from spft_drake.core.gravity import design_matrix

    poses = geometry.sample_workspace(10, rng)
    ident = identify_gravity(poses, truth.wrench(poses))
    A = design_matrix(gravity_direction(poses)).reshape(-1, 4)
    s = np.linalg.svd(A / np.linalg.norm(A, axis=0), compute_uv=False)
    assert ident.condition_number == pytest.approx(s[0] / s[-1], rel=1e-9)


@pytest.mark.parametrize("model, n, force_noise", [("paper", 3, 20.0), ("extended", 12, 1.0)])
def test_standard_errors_stay_honest_with_few_poses_and_a_far_barycenter(geometry, model, n, force_noise):
    # Few degrees of freedom and a barycenter 0.9 m from o1 with noisy forces: the spread of the
    # estimates over noise draws is what the fit reports. The barycenter's error is then mostly the
    # weight's (the delta method's -m/w^2 term), and in the extended model the weight's error is
    # correlated with the moment's, so the term's sign counts.
    from spft_drake.core.calibration_poses import calibration_poses

    rng = np.random.default_rng(23)
    far = GravityModel(3000.0, np.array([0.7, -0.5, 0.25]), model, geometry=geometry if model == "extended" else None)
    poses = calibration_poses(geometry, n) if n > 3 else geometry.sample_workspace(3, rng)
    if n == 3:
        poses[:, 3:] = [[0.0, 0.08, -0.08], [0.05, -0.08, 0.0], [-0.05, 0.0, 0.08]]
    est, reported = [], []
    for _ in range(1500 if n == 3 else 600):
        noise = np.hstack([rng.normal(0, force_noise, (n, 3)), rng.normal(0, 0.05, (n, 3))])
        ident = identify_gravity(poses, far.wrench(poses) + noise, model=model, geometry=geometry)
        est.append(np.r_[ident.model.weight, ident.model.barycenter])
        reported.append(np.r_[ident.weight_std, ident.barycenter_std])
    empirical = np.std(est, axis=0, ddof=1)
    # The reported errors scatter with the residual's few degrees of freedom: compare their RMS.
    np.testing.assert_allclose(np.sqrt(np.mean(np.square(reported), axis=0)), empirical, rtol=0.12)
