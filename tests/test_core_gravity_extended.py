"""The extended gravity model (legs' weight + load-cell offsets): identification, honesty, files."""

import numpy as np
import pytest

from spft_drake.core.calibration_poses import calibration_poses
from spft_drake.core.gravity import GravityModel, identify_gravity, load_calibration, save_calibration
from spft_drake.core.gravity_extended import PARAMETER_NAMES, leg_basis, true_leg_parameters
from spft_drake.core.kinematics import inverse_kinematics, rotation_matrix
from spft_drake.core.wrench import leg_directions, screw_matrix
from spft_drake.errors import SpftInputError

MASS, C = 200.0, np.array([0.05, -0.03, 0.25])


def _truth(geometry, offsets=None):
    return GravityModel(
        weight=MASS * geometry.gravity,
        barycenter=C,
        model="extended",
        leg_parameters=true_leg_parameters(geometry),
        load_cell_offsets=np.zeros(6) if offsets is None else offsets,
        geometry=geometry,
    )


def _random_poses(geometry, rng, n):
    lo, hi = geometry.pose_bounds()
    return rng.uniform(lo, hi, (n, 6))


def test_leg_basis_is_a_lateral_force_per_leg_from_its_moment_balance(geometry, rng):
    """Independent statics: a massless-tip leg on a ball joint, summed by hand.

    For one leg, the moment balance about its base joint B_i of the cylinder
    (mass m_c at s_c from B_i) and the rod (m_r at s_r from A_i) leaves a force
    at A_i perpendicular to the leg of magnitude-per-g
    ``(m_c s_c + m_r (l - s_r)) / l`` times the perpendicular part of gravity.
    Built here from vectors in B, then moved into P at o1.
    """
    legs = geometry.legs
    g = geometry.gravity
    for q in _random_poses(geometry, rng, 5):
        R = rotation_matrix(q[3:])
        wrench = np.zeros(6)
        for i in range(6):
            a_B = q[:3] + R @ geometry.A[i]
            leg = a_B - geometry.B[i]
            length = np.linalg.norm(leg)
            u = leg / length
            gravity = np.array([0.0, 0.0, -g])
            # Moment about B_i of the leg's weights plus the tip force F at a_B: zero,
            # with F perpendicular to u (the cell carries the axial part).
            weight_moment = np.cross(u * legs.cylinder_barycenter_from_base, legs.cylinder_mass * gravity)
            weight_moment += np.cross(u * (length - legs.rod_barycenter_from_platform), legs.rod_mass * gravity)
            # length u x F_on_leg = -weight_moment, F_on_leg perpendicular to u
            # (u x (u x M) = -M for M perpendicular to u).
            F_on_leg = np.cross(u, weight_moment) / length
            np.testing.assert_allclose(np.cross(length * u, F_on_leg), -weight_moment, atol=1e-9)
            F_on_platform_P = R.T @ (-F_on_leg)
            wrench += np.concatenate([F_on_platform_P, np.cross(geometry.A[i], F_on_platform_P)])
        # The axial cells balance gravity, the external load and these lateral
        # forces: G f = W_load + sum of the legs' forces on the platform.
        np.testing.assert_allclose(leg_basis(geometry, q) @ true_leg_parameters(geometry), wrench, atol=1e-9)


def test_noiseless_data_recovers_every_parameter(geometry, rng):
    offsets = rng.normal(0.0, 5.0, 6)
    truth = _truth(geometry, offsets)
    poses = calibration_poses(geometry, 18)
    ident = identify_gravity(poses, truth.wrench(poses), model="extended", geometry=geometry)
    assert ident.parameter_names == PARAMETER_NAMES
    np.testing.assert_allclose(ident.parameters, truth.parameters(), rtol=0, atol=1e-6)
    np.testing.assert_allclose(ident.model.barycenter, C, atol=1e-9)
    assert ident.residual_rms_force < 1e-8 and ident.residual_rms_torque < 1e-8
    # The paper's model on the same data cannot follow the legs and offsets.
    paper = identify_gravity(poses, truth.wrench(poses))
    assert paper.residual_rms_force > 1.0


def test_held_out_poses_extended_error_is_a_tenth_of_the_papers(geometry, rng):
    """Load-cell noise as the station's, 200 samples per calibration pose; error on 500 other poses."""
    G = screw_matrix(geometry, calibration_poses(geometry, 18))
    poses = calibration_poses(geometry, 18)
    truth = _truth(geometry, rng.normal(0.0, 3.0, 6))
    test = _random_poses(geometry, rng, 500)
    worst = {"paper": [], "extended": []}
    for _ in range(5):
        noise = rng.normal(0.0, 4.939, (18, 6)) + rng.normal(0.0, 1.731, (18, 1))
        data = truth.wrench(poses) + np.einsum("nij,nj->ni", G, noise / np.sqrt(200))
        for kind in worst:
            model = identify_gravity(poses, data, model=kind, geometry=geometry).model
            error = model.wrench(test) - truth.wrench(test)
            worst[kind].append((np.linalg.norm(error[:, :3], axis=1).max(), np.abs(error[:, 3:]).max()))
    paper, extended = np.max(worst["paper"], axis=0), np.max(worst["extended"], axis=0)
    assert paper[0] > 10.0  # the legs' weight (and offsets) the paper's model leaves: tens of N
    assert extended[0] < paper[0] / 10 and extended[1] < paper[1] / 5, (paper, extended)


def test_reported_errors_are_honest_and_collinearity_is_named(geometry, rng):
    """Monte Carlo: the parameters' z-scores have unit spread; w, p_r and the offsets are lumped."""
    poses = calibration_poses(geometry, 18)
    truth = _truth(geometry)
    G = screw_matrix(geometry, poses)
    z, corner_ratio = [], []
    lo, hi = geometry.pose_bounds()
    corner = np.where(np.arange(6) % 2, lo, hi)
    for _ in range(200):
        noise = rng.normal(0.0, 1.0, (18, 6)) + rng.normal(0.0, 0.3, (18, 1))
        ident = identify_gravity(
            poses, truth.wrench(poses) + np.einsum("nij,nj->ni", G, noise), model="extended", geometry=geometry
        )
        z.append((ident.parameters - truth.parameters()) / ident.parameter_std)
        error = ident.model.wrench(corner) - truth.wrench(corner)
        corner_ratio.append(np.linalg.norm(error[:3]) / ident.prediction_std[0])
    spread = np.std(z, axis=0)
    assert np.all((0.8 < spread) & (spread < 1.3)), spread
    # The predicted-wrench error bound covers the error at a corner of the box (3 sigma, a few exceptions).
    assert np.mean(np.array(corner_ratio) > 3.0) < 0.03
    groups = ident.collinear
    assert any({"weight", "rod_weight"} <= set(group) for group in groups), groups
    # w alone is much less well determined than the paper model's w on the same data.
    assert ident.parameter_std[0] > 5 * identify_gravity(poses, truth.wrench(poses) + 0.1).weight_std
    assert any("collinear" in line for line in ident.summary_lines())


def test_extended_calibration_file_round_trip_and_errors(geometry, tmp_path, rng):
    truth = _truth(geometry, rng.normal(0.0, 2.0, 6))
    poses = calibration_poses(geometry, 18)
    ident = identify_gravity(poses, truth.wrench(poses), model="extended", geometry=geometry)
    path = tmp_path / "cal.yaml"
    save_calibration(path, ident)
    loaded = load_calibration(path, geometry)
    assert loaded.model == "extended"
    np.testing.assert_array_equal(loaded.parameters(), ident.model.parameters())
    q = _random_poses(geometry, rng, 3)
    np.testing.assert_array_equal(loaded.wrench(q), ident.model.wrench(q))
    with pytest.raises(SpftInputError, match="platform model"):
        load_calibration(path, None)
    text = path.read_text().replace("load_cell_offsets:", "load_cell_offsetz:")
    (tmp_path / "bad.yaml").write_text(text)
    with pytest.raises(SpftInputError, match="load_cell_offsets"):
        load_calibration(tmp_path / "bad.yaml", geometry)
    with pytest.raises(ValueError, match="geometry"):
        identify_gravity(poses, truth.wrench(poses), model="extended")
    with pytest.raises(ValueError, match="unknown gravity model"):
        identify_gravity(poses, truth.wrench(poses), model="fancy", geometry=geometry)
    with pytest.raises(ValueError, match="geometry"):
        GravityModel(weight=1.0, barycenter=np.zeros(3), model="extended")


def test_paper_model_parameters_have_zeros_for_the_extension(geometry):
    model = GravityModel(weight=100.0, barycenter=np.array([0.1, 0.0, 0.2]))
    np.testing.assert_array_equal(model.parameters(), [100.0, 10.0, 0.0, 20.0] + [0.0] * 8)
    # Sanity of the leg geometry used above: legs lean, so gravity has a part across them.
    q = geometry.home_pose
    S = leg_directions(geometry, q)
    assert np.all(np.abs(S[:, 2]) < 0.99) and np.all(inverse_kinematics(geometry, q) > 0)


@pytest.mark.parametrize("off_plane", [False, True])
def test_the_one_pose_formula_is_the_batch_formula_and_the_design_matrix(geometry, rng, off_plane):
    # The loop's per-sample formula, the offline batch formula and the design matrix's columns
    # (leg_basis and G, the route identification takes) are three codings of one model; checked also on
    # joints moved off the reference platform's planes, where a wrong z-term would show.
    import dataclasses

    from spft_drake.core.gravity_extended import extended_wrench

    if off_plane:
        geometry = dataclasses.replace(
            geometry,
            A=np.asarray(geometry.A) + rng.uniform(-0.03, 0.03, (6, 3)),
            B=np.asarray(geometry.B) + rng.uniform(-0.03, 0.03, (6, 3)),
        )
    poses = geometry.sample_workspace(40, rng)
    # Batches keep their shape, whatever it is.
    legs, offsets = rng.normal(size=2) * [30.0, 40.0], rng.normal(size=6) * 20.0
    grid = extended_wrench(geometry, poses.reshape(4, 10, 6), legs, offsets)
    assert grid.shape == (4, 10, 6)
    np.testing.assert_allclose(grid.reshape(40, 6), extended_wrench(geometry, poses, legs, offsets), atol=1e-12)
    for _ in range(5):
        legs = rng.normal(size=2) * [30.0, 40.0]
        offsets = rng.normal(size=6) * 20.0
        batch = extended_wrench(geometry, poses, legs, offsets)
        one = np.array([extended_wrench(geometry, q, legs, offsets) for q in poses])
        np.testing.assert_allclose(one, batch, rtol=0, atol=1e-9)
        designed = leg_basis(geometry, poses) @ legs + screw_matrix(geometry, poses) @ offsets
        np.testing.assert_allclose(batch, designed, rtol=0, atol=1e-9)


@pytest.mark.parametrize("legs", [(0.0, 0.0), (12.0, -7.0)])
def test_load_cell_offsets_are_compensated_with_or_without_leg_terms(geometry, rng, legs):
    # An offset o_i reads as a force o_i along leg i at A_i: G o, in the loop's and the batch's prediction.
    offsets = np.array([4.3, -2.0, 0.0, 1.5, -3.1, 2.2])
    model = GravityModel(
        weight=700.0,
        barycenter=np.array([0.01, -0.02, 0.2]),
        model="extended",
        leg_parameters=np.array(legs),
        load_cell_offsets=offsets,
        geometry=geometry,
    )
    no_offsets = GravityModel(
        weight=700.0,
        barycenter=np.array([0.01, -0.02, 0.2]),
        model="extended",
        leg_parameters=np.array(legs),
        load_cell_offsets=np.zeros(6),
        geometry=geometry,
    )
    poses = geometry.sample_workspace(10, rng)
    expected = screw_matrix(geometry, poses) @ offsets
    np.testing.assert_allclose(model.wrench(poses) - no_offsets.wrench(poses), expected, atol=1e-9)
    for q, e in zip(poses, expected, strict=True):
        np.testing.assert_allclose(model.wrench(q) - no_offsets.wrench(q), e, atol=1e-9)


def test_the_legs_parameters_scale_with_the_gravity_asked_for(geometry):
    at_default = true_leg_parameters(geometry)
    np.testing.assert_allclose(true_leg_parameters(geometry, gravity=2 * geometry.gravity), 2 * at_default)
    np.testing.assert_allclose(true_leg_parameters(geometry, gravity=geometry.gravity), at_default)
