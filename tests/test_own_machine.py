"""Your own machine: the platform file drives the plant, the estimator and every run (issue 11).

Checked on the shipped second platform (``models/examples/compact_hexapod.yaml``)
and on a platform no other test sees (generated here from seeded design
parameters, with the default multibody data), against independent references:
the core's IK at the plant's true pose, the leg statics, the file's masses.
"""

import json

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from spft_drake import MODELS_DIR
from spft_drake.alignment.resolved_run import load_alignment_scenario
from spft_drake.alignment.simulate import simulate
from spft_drake.cli import main
from spft_drake.core.calibration_poses import calibration_poses
from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.core.platform_check import check_platform
from spft_drake.core.platform_design import PlatformDesign, platform_yaml
from spft_drake.errors import SpftInputError
from spft_drake.multibody.leg_statics import gravity_wrench, static_tip_forces
from spft_drake.stations import MakeStewartStation, load_scenario
from spft_drake.stations.machine import resolve_machine
from spft_drake.stations.stewart_station import set_station_pose
from spft_drake.systems.calibration_run import CalibrationRunConfig

pytestmark = pytest.mark.sim

COMPACT = MODELS_DIR / "examples" / "compact_hexapod.yaml"
QUIET = "sensors: {load_cell_noise_std: 0.0, load_cell_common_noise_std: 0.0, encoder_resolution: 0.0}"


@pytest.fixture(scope="module")
def unseen_platform(tmp_path_factory):
    """A hexapod of other proportions than both shipped ones, from seeded design parameters."""
    rng = np.random.default_rng(11)
    design = PlatformDesign(
        name="unseen_hexapod",
        base_radius=float(rng.uniform(0.5, 0.6)),
        platform_radius=float(rng.uniform(0.3, 0.38)),
        base_half_spacing_deg=float(rng.uniform(12, 16)),
        platform_half_spacing_deg=float(rng.uniform(10, 13)),
        home_height=float(rng.uniform(0.6, 0.66)),
        workspace_translation=(0.04, 0.04, 0.04),
        workspace_rotation_deg=(4.0, 4.0, 4.0),
        platform_mass=float(rng.uniform(60, 100)),
        platform_barycenter=(0.0, 0.0, 0.05),
        fixtures_mass=80.0,
        fixtures_barycenter=(0.01, 0.02, 0.2),
    )
    path = tmp_path_factory.mktemp("platform") / "unseen_hexapod.yaml"
    path.write_text(platform_yaml(design))
    return path


@pytest.fixture(params=["compact", "unseen"])
def platform(request, unseen_platform):
    return COMPACT if request.param == "compact" else unseen_platform


def test_both_platforms_pass_the_platform_check(unseen_platform):
    for path in (COMPACT, unseen_platform):
        machine = resolve_machine(load_scenario(overrides=f"platform: {path}"))
        report = check_platform(machine.nominal, leg_radius=machine.multibody.leg.cylinder_radius)
        assert report.passed, report.lines()


def test_the_plant_follows_the_platform_file(platform):
    scenario = load_scenario(overrides=f"platform: {platform}\nfixtures: true\n{QUIET}")
    machine = resolve_machine(scenario)
    assert machine.nominal.source == str(platform)
    station = MakeStewartStation(scenario, machine=machine)
    rng = np.random.default_rng(5)
    for q in [machine.home_pose, *machine.nominal.sample_workspace(3, rng, fraction=0.8)]:
        context = station.CreateDefaultContext()
        set_station_pose(station, context, scenario, q)
        station.GetInputPort("limb_length_command").FixValue(context, inverse_kinematics(machine.nominal, q))
        Simulator(station, context).AdvanceTo(0.3)
        q_true = station.GetOutputPort("platform_pose_true").Eval(context)
        # The plant sits where it was commanded, less the PD's sag under its load (tens of um) ...
        np.testing.assert_allclose(q_true[:3], q[:3], atol=1e-4)
        # ... and its true limb lengths are the file's IK at its true pose, to 1 um.
        np.testing.assert_allclose(
            station.GetOutputPort("limb_lengths_true").Eval(context),
            inverse_kinematics(machine.nominal, q_true),
            atol=1e-6,
        )
        # What ideal load cells read at rest is the leg statics of the file's masses at that pose.
        load = gravity_wrench(machine.mass, machine.barycenter, q_true, machine.nominal.gravity)
        np.testing.assert_allclose(
            station.GetOutputPort("limb_forces_measured").Eval(context),
            static_tip_forces(machine.nominal, q_true, load),
            atol=0.05,
        )


def test_the_plant_weighs_what_the_files_say(platform):
    from spft_drake.stations.stewart_station import station_plant

    scenario = load_scenario(overrides=f"platform: {platform}\nfixtures: true\npayloads: [off_axis_component]")
    machine = resolve_machine(scenario)
    plant = station_plant(MakeStewartStation(scenario, machine=machine))
    context = plant.CreateDefaultContext()
    model = plant.GetModelInstanceByName("stewart_platform")
    platform_mass = plant.GetBodyByName("platform", model).get_mass(context)
    extra = sum(
        plant.CalcTotalMass(context, [plant.GetModelInstanceByName(n)])
        for n in ("fixtures", "payload_off_axis_component")
    )
    g = machine.nominal
    expected = g.platform.mass + g.fixtures.mass + machine.multibody.payloads["off_axis_component"].mass
    assert platform_mass + extra == pytest.approx(expected, rel=1e-12)
    # The rigid system's inertia the dynamic compensation is given is the plant's (Drake's own sum).
    bodies = [plant.GetBodyByName("platform", model).index()]
    bodies += [
        b
        for n in ("fixtures", "payload_off_axis_component")
        for b in plant.GetBodyIndices(plant.GetModelInstanceByName(n))
    ]
    X_WP = plant.GetBodyByName("platform", model).EvalPoseInWorld(context)
    M_WCm_W = plant.CalcSpatialInertia(context, plant.world_frame(), bodies)  # about Wo, in W
    p_WC = M_WCm_W.get_com()
    I_C_W = M_WCm_W.Shift(p_WC).CalcRotationalInertia().CopyToFullMatrix3()
    R = X_WP.rotation().matrix()
    np.testing.assert_allclose(R.T @ I_C_W @ R, machine.rotational_inertia, atol=1e-9)
    np.testing.assert_allclose(X_WP.inverse().multiply(p_WC), machine.barycenter, atol=1e-12)


def test_reference_inertia_is_the_demo_figure():
    # The figure the demo scenario used to carry by hand (19.584, 24.764, 18.841 kg m^2 on the diagonal).
    machine = resolve_machine(load_scenario(overrides="payloads: [off_axis_component]"))
    np.testing.assert_allclose(np.diag(machine.rotational_inertia), [19.584, 24.764, 18.841], atol=1e-3)
    assert machine.leg_own_inertia == pytest.approx(0.341, abs=1e-3)


def test_calibration_identifies_the_files_weight(platform, calibrate_on_station):
    # Noise-free sensors: the extended model (legs' weight and load-cell offsets) recovers the file's masses.
    scenario = load_scenario(overrides=f"platform: {platform}\nfixtures: true\n{QUIET}")
    machine = resolve_machine(scenario)
    config = CalibrationRunConfig(settle_time=0.1, average_time=0.05, max_speed=0.1, max_angular_speed=0.3)
    ident, _ = calibrate_on_station(scenario, config, calibration_poses(machine.nominal, 12), machine=machine)
    # Within its own standard error, and within 0.5 N (the PD's sag, the legs' dynamics at rest).
    assert abs(ident.model.weight - machine.weight) <= max(ident.weight_std, 0.5)
    np.testing.assert_allclose(ident.model.barycenter, machine.barycenter, atol=5e-4)


@pytest.mark.slow
def test_closed_loop_demo_aligns_on_the_second_platform(tmp_path):
    # The demo scenario on the compact hexapod, with a shorter calibration (8 poses, quicker moves and
    # settling: 9 s, not 20) and a shorter way to the target (a third of the demo's in each of the six axes).
    scenario = load_alignment_scenario(
        overrides=f"station: {{platform: {COMPACT}}}\n"
        "calibration: {n_poses: 8, timing: {settle_time: 0.15, average_time: 0.1, max_speed: 0.1,"
        " max_angular_speed: 0.3}}\n"
        "target_pose_offset: [0.01, -0.007, 0.003, 0.0175, -0.006, 0.0116]"
    )
    result = simulate(scenario, output_dir=tmp_path, record=False, progress=None)
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["converged"] and result.summary["converged"]
    assert s["final_position_error_mm"] <= 0.1 and s["final_orientation_error_deg"] <= 0.01
    assert not s["limits_hit"]
    assert s["faults"] == [] and s["stops"] == []  # the fault monitor stays quiet on this machine too
    assert s["calibration"]["true_weight_N"] == pytest.approx(resolve_machine(scenario.station).weight)


def test_a_failed_calibration_stops_the_run_cleanly(tmp_path, capsys):
    # Load cells offset by +5 kN each in tension: the paper's model finds a negative weight and refuses.
    # (The fault monitor is off: offsets this large are faults it stops on before the identification,
    # a limb over-force and encoders that disagree with the cells' sag; tests/test_safety_closed_loop.py.)
    out = tmp_path / "run"
    code = main(
        [
            "simulate",
            "--no-replay",
            "-o",
            str(out),
            "--set",
            "station: {sensors: {load_cell_offset: [5000, 5000, 5000, 5000, 5000, 5000]}}\n"
            "fault_monitor: {enabled: false}\n"
            "calibration: {gravity_model: paper, n_poses: 4, timing: {settle_time: 0.05, average_time: 0.05,"
            " max_speed: 0.1, max_angular_speed: 0.3}}",
        ]
    )
    err = capsys.readouterr()
    assert code == 1
    assert "Traceback" not in err.err + err.out
    assert "CALIBRATION FAILED" in err.out and "not positive" in err.out
    summary = json.loads((out / "summary.json").read_text())
    assert summary["converged"] is False and summary["reason"].startswith("calibration failed")
    assert summary["simulated_time_s"] < 10.0  # stopped at once, not after max_alignment_time


def test_a_platform_whose_files_disagree_is_refused(tmp_path):
    # A multibody file that cannot be read is named with the platform file that points to it.
    text = COMPACT.read_text().replace("multibody: compact_hexapod_multibody.yaml", "multibody: missing.yaml")
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(SpftInputError, match="multibody") as e:
        load_scenario(overrides=f"platform: {path}")
    assert str(path) in str(e.value)
