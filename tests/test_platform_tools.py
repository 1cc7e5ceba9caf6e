"""``spft platform new`` / ``check``: the generator, the check's figures against independent sums, bad input."""

import argparse
import itertools
import json
import math
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from spft_drake import DIAGRAMS_DIR, MODELS_DIR
from spft_drake.core.geometry import REFERENCE_PLATFORM, load_platform
from spft_drake.core.kinematics import inverse_kinematics, rotation_matrix
from spft_drake.core.platform_check import (
    COND_G_CEILING,
    SIGMA_MIN_FLOOR,
    U_JOINT_ANGLE_LIMIT_DEG,
    check_platform,
    segment_distances,
    workspace_poses,
)
from spft_drake.core.platform_design import (
    STROKE_MARGIN_FRACTION,
    PlatformDesign,
    design_geometry,
    joint_centres,
    platform_yaml,
)
from spft_drake.errors import SpftInputError
from spft_drake.platform_cli import add_parsers

COMPACT = MODELS_DIR / "examples" / "compact_hexapod.yaml"
COMPACT_MULTIBODY = MODELS_DIR / "examples" / "compact_hexapod_multibody.yaml"

#: The compact hexapod's design (models/examples/compact_hexapod.yaml is this, written by the generator).
COMPACT_DESIGN = PlatformDesign(
    name="compact_hexapod",
    base_radius=0.40,
    platform_radius=0.26,
    base_half_spacing_deg=15.0,
    platform_half_spacing_deg=7.0,
    home_height=0.48,
    workspace_translation=(0.04, 0.04, 0.04),
    workspace_rotation_deg=(5.0, 5.0, 5.0),
    gravity=9.81,
    platform_mass=32.0,
    platform_barycenter=(0.0, 0.0, 0.04),
    fixtures_mass=45.0,
    fixtures_barycenter=(0.02, -0.01, 0.18),
    cylinder_mass=4.0,
    cylinder_barycenter_from_base=0.15,
    rod_mass=1.5,
    rod_barycenter_from_platform=0.12,
    multibody="compact_hexapod_multibody.yaml",
)


@pytest.fixture
def spft(monkeypatch, capsys):
    """Run ``spft`` through ``spft_drake.cli.main`` (its real error handling) with the platform commands in.

    Returns a function argv -> (exit status, stdout, stderr).
    """
    from spft_drake import cli

    original = cli.build_parser

    def build():
        parser = original()
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        if "platform" not in sub.choices:  # until the lead wires spft_drake.platform_cli into cli.py
            add_parsers(sub)
        return parser

    monkeypatch.setattr(cli, "build_parser", build)

    def run(argv):
        capsys.readouterr()
        code = cli.main([str(a) for a in argv])
        out, err = capsys.readouterr()
        return code, out, err

    return run


def _own_parser_run(argv):
    """The brief's way: a parser of our own, the command's function called directly."""
    p = argparse.ArgumentParser()
    sub = p.add_subparsers(dest="command")
    add_parsers(sub)
    args = p.parse_args([str(a) for a in argv])
    return args.func(args)


# --------------------------------------------------------------------------- the generator


def test_generator_reproduces_the_reference_joint_centres():
    ref = load_platform(REFERENCE_PLATFORM)
    A, B = joint_centres(PlatformDesign(base_radius=0.65, platform_radius=0.45))
    np.testing.assert_allclose(A, ref.A, rtol=0, atol=1e-9)
    np.testing.assert_allclose(B, ref.B, rtol=0, atol=1e-9)
    # The layout the brief states: leg 1 from -10 deg to -50 deg, leg 2 from +10 deg to +50 deg.
    ang = np.degrees(np.arctan2(A[:, 1], A[:, 0])), np.degrees(np.arctan2(B[:, 1], B[:, 0]))
    np.testing.assert_allclose(ang[0][:2], [-50.0, 50.0], atol=1e-12)
    np.testing.assert_allclose(ang[1][:2], [-10.0, 10.0], atol=1e-12)


def test_reference_design_with_its_stroke_is_the_reference_file(tmp_path):
    path = tmp_path / "ref.yaml"
    path.write_text(platform_yaml(PlatformDesign(stroke_min=0.65, stroke_max=0.99)))
    got, want = load_platform(path).to_dict(), load_platform(REFERENCE_PLATFORM).to_dict()
    got.pop("source"), want.pop("source")
    assert json.dumps(got, sort_keys=True) == json.dumps(want, sort_keys=True)


def test_derived_stroke_covers_the_workspace_with_its_margin():
    g = design_geometry(COMPACT_DESIGN)
    lengths = inverse_kinematics(g, workspace_poses(g, 2000, 0))
    lo, hi = lengths.min(), lengths.max()
    margin = STROKE_MARGIN_FRACTION * (hi - lo)
    # Rounded outwards to 1 mm: at least the margin, less than the margin + 1 mm.
    assert lo - margin - 1e-3 < g.stroke.min_length <= lo - margin + 1e-12
    assert hi + margin - 1e-12 <= g.stroke.max_length < hi + margin + 1e-3


def test_platform_new_round_trips_through_load_platform(tmp_path, spft):
    (tmp_path / "mb.yaml").write_text((MODELS_DIR / "multibody.yaml").read_text())
    out = tmp_path / "p.yaml"
    code, stdout, err = spft(
        [
            "platform", "new", "-o", out, "--name", "trial-1", "--base-radius", 0.55, "--platform-radius", 0.31,
            "--base-half-spacing", 12.5, "--platform-half-spacing", 10, "--home-height", 0.61,
            "--stroke", 0.5, 0.8, "--workspace-translation", 0.03, 0.02, 0.01, "--workspace-rotation", 4, 3, 2,
            "--platform-mass", 50, "--platform-barycenter", 0.001, -0.002, 1e-5, "--fixtures-mass", 0,
            "--fixtures-barycenter", 0, 0, 0.1, "--gravity", 9.80665, "--cylinder-mass", 6,
            "--cylinder-barycenter", 0.2, "--rod-mass", 2, "--rod-barycenter", 0.1, "--multibody", "mb.yaml",
        ]
    )  # fmt: skip
    assert code == 0, err
    assert f"wrote {out}" in stdout and "check passed" in stdout
    g = load_platform(out)
    assert g.name == "trial-1"
    # Radii and spacing recomputed from the loaded joint centres.
    np.testing.assert_allclose(np.linalg.norm(g.B, axis=1), 0.55, atol=1e-11)
    np.testing.assert_allclose(np.linalg.norm(g.A, axis=1), 0.31, atol=1e-11)
    np.testing.assert_allclose(g.A[:, 2], 0.0, atol=0)
    aB = np.degrees(np.arctan2(g.B[:, 1], g.B[:, 0]))
    aA = np.degrees(np.arctan2(g.A[:, 1], g.A[:, 0]))
    for k in range(3):
        # Base pair k: centred at 120k deg, 2 x 12.5 deg apart; the platform joints of its legs at 120k -+ 50 deg.
        assert (aB[2 * k + 1] - aB[2 * k]) % 360 == pytest.approx(25.0, abs=1e-9)
        assert ((aB[2 * k] + aB[2 * k + 1]) / 2) % 360 == pytest.approx((120.0 * k) % 360, abs=1e-9)
        assert (aA[2 * k + 1] - aA[2 * k]) % 360 == pytest.approx(100.0, abs=1e-9)
    # Platform pairs (legs 2-3, 4-5, 6-1) centred at 60/180/300 deg, 2 x 10 deg apart.
    for a, b, centre in ((1, 2, 60.0), (3, 4, 180.0), (5, 0, 300.0)):
        assert (aA[b] - aA[a]) % 360 == pytest.approx(20.0, abs=1e-9)
        assert (aA[a] + 10.0) % 360 == pytest.approx(centre, abs=1e-9)
    assert g.nominal_height == 0.61
    np.testing.assert_array_equal(g.workspace.translation, [0.03, 0.02, 0.01])
    np.testing.assert_allclose(np.degrees(g.workspace.rotation), [4, 3, 2], rtol=1e-15)
    assert (g.stroke.min_length, g.stroke.max_length) == (0.5, 0.8)
    assert g.gravity == 9.80665
    assert g.platform.mass == 50 and g.fixtures.mass == 0
    np.testing.assert_array_equal(g.platform.barycenter, [0.001, -0.002, 1e-5])
    np.testing.assert_array_equal(g.fixtures.barycenter, [0, 0, 0.1])
    assert (g.legs.cylinder_mass, g.legs.cylinder_barycenter_from_base) == (6, 0.2)
    assert (g.legs.rod_mass, g.legs.rod_barycenter_from_platform) == (2, 0.1)
    assert Path(g.multibody) == (tmp_path / "mb.yaml").resolve()
    # The file says which parameters made it.
    text = out.read_text()
    assert "--base-radius 0.55" in text and "--home-height 0.61" in text and "stroke given" in text
    assert "--platform-half-spacing" not in text  # the reference's value: left out of the command


def test_platform_new_defaults_are_the_reference_platform(tmp_path):
    out = tmp_path / "default.yaml"
    assert _own_parser_run(["platform", "new", "-o", out]) == 0
    g, ref = load_platform(out), load_platform(REFERENCE_PLATFORM)
    np.testing.assert_allclose(g.A, ref.A, atol=1e-12)
    np.testing.assert_allclose(g.B, ref.B, atol=1e-12)
    assert g.nominal_height == ref.nominal_height and g.gravity == ref.gravity
    np.testing.assert_array_equal(g.platform.barycenter, ref.platform.barycenter)
    np.testing.assert_array_equal(g.fixtures.barycenter, ref.fixtures.barycenter)
    assert (g.platform.mass, g.fixtures.mass, g.legs) == (ref.platform.mass, ref.fixtures.mass, ref.legs)
    np.testing.assert_array_equal(g.workspace.half_widths, ref.workspace.half_widths)
    # The derived stroke holds the reference's workspace need (0.674-0.965 m) with a margin.
    assert 0.60 < g.stroke.min_length < 0.6736 and 0.9646 < g.stroke.max_length < 1.05


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"base_radius": -0.1}, "base_radius"),
        ({"platform_radius": 0.0}, "platform_radius"),
        ({"base_half_spacing_deg": 60.0}, "base_half_spacing_deg"),
        ({"platform_half_spacing_deg": 0.0}, "platform_half_spacing_deg"),
        ({"home_height": math.nan}, "home_height"),
        ({"platform_mass": 0.0}, "platform_mass"),
        ({"fixtures_mass": -1.0}, "fixtures_mass"),
        ({"cylinder_mass": 0.0}, "cylinder_mass"),
        ({"rod_barycenter_from_platform": -0.1}, "rod_barycenter_from_platform"),
        ({"gravity": 0.0}, "gravity"),
        ({"workspace_translation": (0.05, 0.05)}, "workspace_translation"),
        ({"workspace_translation": (0.05, 0.05, 0.8)}, "workspace_translation"),
        ({"workspace_rotation_deg": (5.0, 50.0, 5.0)}, "workspace_rotation_deg"),
        ({"platform_barycenter": (0.0, 0.0, math.inf)}, "platform_barycenter"),
        ({"stroke_min": 0.6}, "stroke"),
        ({"stroke_min": 0.9, "stroke_max": 0.8}, "stroke_max"),
        ({"stroke_min": 0.85, "stroke_max": 0.95}, "stroke"),  # home needs 0.8166 m
        ({"name": "two words"}, "name"),
        ({"multibody": ""}, "multibody"),
    ],
)
def test_design_parameters_are_validated(change, field):
    with pytest.raises(SpftInputError) as e:
        PlatformDesign(**change)
    assert e.value.field == field
    assert "accepted" in str(e.value) or "expected" in str(e.value) or "both" in str(e.value)


def test_range_message_states_the_accepted_range():
    with pytest.raises(SpftInputError, match=r"accepted range: a finite number in \(0, 60\) deg"):
        PlatformDesign(base_half_spacing_deg=75.0)


def test_new_with_a_bad_parameter_exits_2_and_writes_nothing(tmp_path, spft):
    out = tmp_path / "p.yaml"
    code, stdout, err = spft(["platform", "new", "-o", out, "--base-radius", -0.65])
    assert code == 2
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "--base-radius" in err and "(0, 10]" in err
    assert not out.exists() and list(tmp_path.iterdir()) == []
    # An existing file is left as it was.
    out.write_text("keep me\n")
    code, _, err = spft(["platform", "new", "-o", out, "--platform-half-spacing", 61])
    assert code == 2 and "--platform-half-spacing" in err and out.read_text() == "keep me\n"
    # A multibody file that is not there is refused before anything is written.
    code, _, err = spft(["platform", "new", "-o", tmp_path / "q.yaml", "--multibody", "missing.yaml"])
    assert code == 2 and "--multibody" in err and not (tmp_path / "q.yaml").exists()


def test_own_parser_raises_the_input_error(tmp_path):
    with pytest.raises(SpftInputError) as e:
        _own_parser_run(["platform", "new", "-o", tmp_path / "p.yaml", "--home-height", -1])
    assert e.value.field == "--home-height (home_height)"


# --------------------------------------------------------------------------- shipped platforms


def test_compact_hexapod_file_is_the_generators_output():
    assert COMPACT.read_text() == platform_yaml(COMPACT_DESIGN)
    g = load_platform(COMPACT)
    assert Path(g.multibody) == COMPACT_MULTIBODY.resolve()
    assert g.name == "compact_hexapod"
    # Clearly a different machine from the reference.
    ref = load_platform(REFERENCE_PLATFORM)
    assert np.linalg.norm(g.B[0]) == pytest.approx(0.40) and np.linalg.norm(ref.B[0]) == pytest.approx(0.65)


def test_compact_workspace_holds_the_demo_target_with_room():
    g = load_platform(COMPACT)
    target = np.array(yaml.safe_load((DIAGRAMS_DIR / "alignment.yaml").read_text())["target_pose_offset"])
    assert np.all(np.abs(target) * 1.25 < g.workspace.half_widths), (target, g.workspace.half_widths)


def test_compact_multibody_data_fits_the_machine():
    from spft_drake.multibody.model_data import load_multibody_data

    ref = load_multibody_data(MODELS_DIR / "multibody.yaml")
    data = load_multibody_data(load_platform(COMPACT).multibody)
    assert (data.leg.kp, data.leg.kd, data.leg.effort_limit) == (2e7, 4e4, 2e4)
    assert sorted(data.payloads) == sorted(ref.payloads) == ["known_load_15kg", "off_axis_component"]
    for name, payload in data.payloads.items():
        assert payload.mass == ref.payloads[name].mass
        assert payload.barycenter == ref.payloads[name].barycenter
        # Each box stands on the platform's top face.
        assert payload.barycenter[2] - payload.size[2] / 2 == pytest.approx(data.platform.thickness, abs=1e-12)
    box = data.payloads["off_axis_component"]
    corners = np.abs(np.array(box.barycenter[:2])) + np.array(box.size[:2]) / 2
    assert np.hypot(*corners) < data.platform.radius  # its footprint is on the disc
    assert np.prod(data.fixtures.size) < np.prod(ref.fixtures.size)
    g = load_platform(COMPACT)
    assert data.leg.cylinder_length < g.stroke.min_length
    assert data.leg.cylinder_length + data.leg.rod_length > g.stroke.max_length
    assert data.platform.radius > np.linalg.norm(g.A[0]) and data.base.radius > np.linalg.norm(g.B[0])


@pytest.mark.parametrize("path", [REFERENCE_PLATFORM, COMPACT], ids=["reference", "compact"])
def test_check_passes_the_shipped_platforms(path, spft):
    code, out, err = spft(["platform", "check", path])
    assert code == 0, err
    assert err == ""
    assert "PASSED" in out.splitlines()[0]
    code, out, _ = spft(["platform", "check", path, "--json"])
    report = json.loads(out)
    assert code == 0 and report["passed"] is True and report["failures"] == []
    assert report["cond_G"]["max"] < COND_G_CEILING and report["sigma_min_length_jacobian"]["min"] > SIGMA_MIN_FLOOR


def _corners_and_home(g):
    signs = np.array(list(itertools.product((-1.0, 1.0), repeat=6)))
    return np.vstack([g.home_pose + signs * g.workspace.half_widths, g.home_pose])


def _G_by_hand(g, q):
    """G (eq. 12) from the definitions: S_i = (A_i - R^T (B_i - M)) / |..|, S_0i = A_i x S_i."""
    R = rotation_matrix(q[3:])
    cols = []
    for a, b in zip(g.A, g.B, strict=True):
        s = a - R.T @ (b - q[:3])
        s = s / np.linalg.norm(s)
        cols.append(np.concatenate([s, np.cross(a, s)]))
    return np.array(cols).T


def _numeric_jacobian(g, q, h=1e-6):
    J = np.empty((6, 6))
    for k in range(6):
        dq = np.zeros(6)
        dq[k] = h
        J[:, k] = (inverse_kinematics(g, q + dq) - inverse_kinematics(g, q - dq)) / (2 * h)
    return J


@pytest.mark.parametrize("path", [REFERENCE_PLATFORM, COMPACT], ids=["reference", "compact"])
def test_check_figures_match_an_independent_computation(path):
    g = load_platform(path)
    c = check_platform(g, leg_radius=0.02, n_interior=0)
    poses = _corners_and_home(g)
    assert c.n_poses == 65
    # Limb range: inverse kinematics at the 64 corners (and home).
    lengths = inverse_kinematics(g, poses)
    assert c.limb_range == (pytest.approx(lengths.min(), abs=1e-15), pytest.approx(lengths.max(), abs=1e-15))
    # cond(G) from numpy on G built from the paper's definitions.
    conds = [np.linalg.cond(_G_by_hand(g, q)) for q in poses]
    assert c.cond_max == pytest.approx(max(conds), rel=1e-9)
    cond_home = np.linalg.cond(_G_by_hand(g, g.home_pose))
    assert cond_home <= c.cond_max
    # sigma_min(dl/dq) from a finite-difference Jacobian.
    sig = [np.linalg.svd(_numeric_jacobian(g, q), compute_uv=False)[-1] for q in poses]
    assert c.sigma_min == pytest.approx(min(sig), rel=1e-6)
    # U-joint angle: arccos of the leg direction against the home direction.
    home_dir = g.A + g.home_pose[:3] - g.B
    home_dir /= np.linalg.norm(home_dir, axis=1, keepdims=True)
    worst = 0.0
    for q in poses:
        L = g.A @ rotation_matrix(q[3:]).T + q[:3] - g.B
        L /= np.linalg.norm(L, axis=1, keepdims=True)
        worst = max(worst, np.degrees(np.arccos(np.clip(np.sum(L * home_dir, axis=1), -1, 1))).max())
    assert c.u_joint_angle_max_deg == pytest.approx(worst, abs=1e-6)
    assert 0 < c.u_joint_angle_max_deg < U_JOINT_ANGLE_LIMIT_DEG
    # Leg clearance: brute force over points along every pair of legs at the reported pose.
    q = c.leg_distance_pose
    tips = g.A @ rotation_matrix(q[3:]).T + q[:3]
    u = np.linspace(0.0, 1.0, 401)[:, None]
    brute = min(
        np.min(
            np.linalg.norm((g.B[i] + u * (tips[i] - g.B[i]))[:, None] - (g.B[j] + u * (tips[j] - g.B[j]))[None], axis=2)
        )
        for i, j in itertools.combinations(range(6), 2)
    )
    assert c.leg_distance_min <= brute + 1e-12
    assert c.leg_distance_min == pytest.approx(brute, abs=2e-3)


def test_check_reports_known_figures_of_the_reference():
    c = check_platform(load_platform(REFERENCE_PLATFORM), leg_radius=0.045)
    # kinematics.py's comment: sigma_min(dl/dq) 0.519 at x = y = -50 mm, z = +50 mm, all angles -5 deg.
    assert c.sigma_min == pytest.approx(0.519, abs=5e-4)
    np.testing.assert_allclose(c.sigma_min_pose - c.home_pose, [-0.05, -0.05, 0.05] + [-math.radians(5)] * 3)
    # The file's comment: the workspace needs 0.674-0.965 m; cond(G) about 3.5-4.1.
    assert c.limb_range[0] == pytest.approx(0.674, abs=1e-3) and c.limb_range[1] == pytest.approx(0.965, abs=1e-3)
    assert 3.4 < c.cond_max < 4.2
    # Two legs of a platform pair: their platform joints are 2 x 0.45 sin(10 deg) apart.
    assert c.leg_distance_min <= 2 * 0.45 * math.sin(math.radians(10)) + 1e-12
    assert c.passed and c.failures == ()


def test_check_is_fast():
    g = load_platform(REFERENCE_PLATFORM)
    check_platform(g, leg_radius=0.045, n_interior=10)  # warm
    t0 = time.perf_counter()
    c = check_platform(g, leg_radius=0.045, n_interior=2000)
    assert time.perf_counter() - t0 < 2.0
    assert c.n_poses == 2065


def test_check_is_seeded():
    g = load_platform(COMPACT)
    a, b = check_platform(g, leg_radius=0.02, seed=3), check_platform(g, leg_radius=0.02, seed=3)
    assert a.to_dict() == b.to_dict()
    assert check_platform(g, leg_radius=0.02, seed=4).to_dict() != a.to_dict()


def test_segment_distances_against_brute_force(rng):
    p1, q1, p2, q2 = (rng.normal(size=(50, 3)) for _ in range(4))
    q2[:5] = p2[:5] + 0.7 * (q1[:5] - p1[:5])  # parallel pairs
    d, s, t = segment_distances(p1, q1, p2, q2)
    u = np.linspace(0, 1, 801)[:, None]
    for k in range(50):
        pts1 = p1[k] + u * (q1[k] - p1[k])
        pts2 = p2[k] + u * (q2[k] - p2[k])
        brute = np.min(np.linalg.norm(pts1[:, None] - pts2[None], axis=2))
        assert d[k] <= brute + 1e-12
        assert d[k] == pytest.approx(brute, abs=5e-3)
        gap = (p1[k] + s[k] * (q1[k] - p1[k])) - (p2[k] + t[k] * (q2[k] - p2[k]))
        assert np.linalg.norm(gap) == pytest.approx(d[k], abs=1e-12)


# --------------------------------------------------------------------------- bad platforms


def _check_fails(spft, path, *fields):
    code, out, err = spft(["platform", "check", path])
    assert code == 2
    assert "Traceback" not in err and "FAILED" in out
    lines = err.splitlines()
    assert lines[-1].startswith(f"spft platform check: {path}: not a usable platform")
    for line in lines[:-1]:
        assert line.startswith(f"{path}: field '") and "accepted" in line
    for field in fields:
        assert any(line.startswith(f"{path}: field '{field}'") for line in lines[:-1]), (field, err)
        assert field in lines[-1]
    return lines


def test_stroke_too_short_fails_naming_the_stroke(tmp_path, spft):
    path = tmp_path / "short.yaml"
    assert spft(["platform", "new", "-o", path, "--stroke", 0.70, 0.90])[0] == 0
    lines = _check_fails(spft, path, "stroke.max_length", "stroke.min_length", "workspace.translation")
    assert "0.9646 m" in lines[0]  # the length needed, the accepted bound
    c = check_platform(load_platform(path), leg_radius=0.045)
    assert not c.passed and c.poses_outside_stroke > 0 and c.tightest_stroke_margin < 0


def test_stroke_just_short_names_only_the_limit(tmp_path, spft):
    path = tmp_path / "short.yaml"
    assert spft(["platform", "new", "-o", path, "--stroke", 0.65, 0.96])[0] == 0
    lines = _check_fails(spft, path, "stroke.max_length")
    assert len(lines) == 2


@pytest.mark.parametrize(
    ("option", "value", "field"),
    [("--platform-half-spacing", 2, "platform_joints"), ("--base-half-spacing", 3, "base_joints")],
)
def test_legs_too_close_fail_naming_the_joints(tmp_path, spft, option, value, field):
    path = tmp_path / "close.yaml"
    code, out, _ = spft(["platform", "new", "-o", path, option, value])
    assert code == 0 and "check FAILED" in out
    lines = _check_fails(spft, path, field)
    assert len(lines) == 2 and "legs" in lines[0] and "90.0 mm" in lines[0]


def test_crossed_legs_fail_naming_the_platform_joints(tmp_path, spft):
    text = REFERENCE_PLATFORM.read_text()
    a2, a3 = "  - [0.289254424359, 0.344719999404, 0.0]\n", "  - [0.153909064497, 0.422861679354, 0.0]\n"
    assert a2 + a3 in text
    path = tmp_path / "crossed.yaml"
    path.write_text(text.replace(a2 + a3, a3 + a2))
    lines = _check_fails(spft, path, "platform_joints")
    assert any("legs 2 and 3" in line and "cross" in line for line in lines)
    c = check_platform(load_platform(path), leg_radius=0.045)
    assert c.leg_distance_min < 1e-9 and c.leg_distance_end == "crossing"


@pytest.mark.parametrize(
    ("argv", "field"),
    [
        (["--workspace-translation", 0.3, 0.3, 0.3, "--stroke", 0.65, 0.99], "workspace.translation"),
        (["--workspace-rotation", 40, 40, 40], "workspace.rotation_deg"),
    ],
)
def test_workspace_too_large_fails_naming_the_workspace(tmp_path, spft, argv, field):
    path = tmp_path / "big.yaml"
    assert spft(["platform", "new", "-o", path, *argv])[0] == 0
    _check_fails(spft, path, field)
    c = check_platform(load_platform(path), leg_radius=0.045)
    assert c.u_joint_angle_max_deg > U_JOINT_ANGLE_LIMIT_DEG


def test_rotation_workspace_too_large_is_near_singular(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_text(platform_yaml(PlatformDesign(workspace_rotation_deg=(40.0, 40.0, 40.0))))
    c = check_platform(load_platform(path), leg_radius=0.045)
    fields = {f.field for f in c.failures}
    assert c.sigma_min < SIGMA_MIN_FLOOR and c.cond_max > COND_G_CEILING
    assert fields == {"workspace.rotation_deg"}  # fine at home: the workspace is what to change


def test_check_bad_input_exits_2_with_one_line(tmp_path, spft):
    code, _, err = spft(["platform", "check", tmp_path / "none.yaml"])
    assert code == 2 and err.count("\n") == 1 and "cannot read file" in err
    code, _, err = spft(["platform", "check", REFERENCE_PLATFORM, "--samples", -1])
    assert code == 2 and err.count("\n") == 1 and "--samples" in err
    code, _, err = spft(["platform"])
    assert code == 2 and "new or check" in err


def test_check_with_bad_multibody_data_exits_2_with_one_line(tmp_path, spft):
    bad = (MODELS_DIR / "multibody.yaml").read_text().replace("cylinder_radius: 0.045", "cylinder_radius: -0.045")
    assert "cylinder_radius: -0.045" in bad
    (tmp_path / "mb.yaml").write_text(bad)
    path = tmp_path / "p.yaml"
    path.write_text(platform_yaml(PlatformDesign(multibody="mb.yaml")))
    code, out, err = spft(["platform", "check", path])
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "Traceback" not in err and "cylinder_radius" in err and "mb.yaml" in err
