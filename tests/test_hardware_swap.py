"""The swap: the alignment over memq:// against the fake hardware ends where the pure simulation ends.

The reference is ``simulate`` on the simulated station (operator, estimator
and controller in one diagram). The swap is ``spft simulate --hardware
--in-process``: the same scenario's diagram on the hardware station, the
fake hardware (simulated station + the same simulated operator) on the other
side of a ``memq://`` bus, in lockstep. Only the link differs (a status and
a command in flight each way), so the operator lets go at the same target.
"""

import json

import numpy as np
import pytest

from spft_drake.alignment.metrics import pose_errors
from spft_drake.alignment.resolved_run import load_alignment_scenario, resolve_run
from spft_drake.alignment.simulate import simulate
from spft_drake.cli import main
from spft_drake.core.operator_model import pose_error

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def overrides(paper_calibration):
    """A short alignment (1 mm and 0.1 deg, from a calibration file) as --set text."""
    return f"""
calibration: {{run: false, file: {paper_calibration}}}
target_pose_offset: [0.001, 0.0, 0.0, 0.0, 0.0, 0.00175]
operator: {{start_delay: 0.2}}
max_alignment_time: 15.0
hold_after_aligned: 0.3
"""


@pytest.mark.slow
def test_alignment_over_memq_reaches_the_pure_simulation_final_pose(overrides, tmp_path, capsys):
    scenario = load_alignment_scenario(overrides=overrides)
    reference = simulate(scenario, output_dir=None, record=False, progress=None)
    assert reference.summary["converged"]
    q_sim = reference.logs["pose_true"][1][-1]

    code = main(["simulate", "--hardware", "--in-process", "-o", str(tmp_path), "--set", overrides])
    out = capsys.readouterr().out
    assert code == 0, out
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["hardware"] and summary["in_process"] and summary["converged"]
    assert summary["lcm_url"] == "memq://"
    assert "enabled" in out and "ALIGNED (true pose)" in out
    # The link never tripped: no protective stop once enabled.
    assert summary["protective_stops"] == 0 and summary["station_trips"] == 0
    q_hw = np.array(summary["final_pose_true"])
    # Both at the target within its tolerances, and so within them of each other.
    dp, dr = pose_error(q_hw, q_sim)
    assert np.linalg.norm(dp) <= scenario.position_tolerance, (q_hw, q_sim)
    assert np.linalg.norm(dr) <= scenario.orientation_tolerance, (q_hw, q_sim)
    target = resolve_run(scenario).target_pose
    ep, er = pose_errors(np.vstack([q_hw, q_sim]), target)
    assert np.all(ep <= scenario.position_tolerance) and np.all(er <= scenario.orientation_tolerance)
    # The estimate the hardware diagram ends on agrees with the truth it cannot see (encoders: 0.05 mm).
    dp_est, _ = pose_error(np.array(summary["final_pose_estimated"]), q_hw)
    assert np.linalg.norm(dp_est) < 1e-4
    # Similar runs, not only similar ends: the operator lets go within a few seconds of each other. The
    # hardware run ends hold_after_aligned after they first let go (its time_to_align_s), so it is held to
    # the pure simulation's first let-go, not to its last (a correction may follow there, at the band's edge).
    t_aligned, aligned = reference.logs["operator_aligned"]
    t_start = reference.summary["operator_start_s"]
    first = t_aligned[np.flatnonzero((t_aligned >= t_start) & (aligned[:, 0] > 0.5))[0]] - t_start
    assert abs(summary["time_to_align_s"] - first) < 3.0, (summary["time_to_align_s"], first)
    assert (tmp_path / "diagram.dot").stat().st_size > 1000
    # The statuses as received, twice: a limb log and the bus in lcm-logger's format. Both go
    # through the offline CLI to the same numbers, one row per status.
    assert {"limb_log", "bus_log"} <= set(summary["outputs"])
    cal = overrides.split("file: ")[1].split("}")[0]
    for name in ("limb_log.csv", "bus.lcm"):
        assert (
            main(["estimate", str(tmp_path / name), "--calibration", cal, "-o", str(tmp_path / f"{name}.est.csv")]) == 0
        )
    from_csv = (tmp_path / "limb_log.csv.est.csv").read_text().splitlines()
    from_lcm = (tmp_path / "bus.lcm.est.csv").read_text().splitlines()
    assert from_csv == from_lcm and len(from_csv) > 1000
    assert from_csv[0].split(",")[:14] == "t,x,y,z,alpha,beta,gamma,Fx,Fy,Fz,Mx,My,Mz,status".split(",")
    assert "status_sequence" in from_csv[0] and "lcm_event" in from_csv[0]


def test_simulate_hardware_bad_input(tmp_path, capsys):
    assert main(["simulate", "--in-process", "-o", str(tmp_path)]) == 2
    assert "--in-process" in capsys.readouterr().err
    bad = tmp_path / "driver.yaml"
    bad.write_text("driver: {watchdog: {max_status_age: -1}}\n")
    assert main(["simulate", "--hardware", "--driver", str(bad), "-o", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "driver.watchdog" in err and "max_status_age" in err and "Traceback" not in err
    assert main(["fake-hardware", "--driver", str(tmp_path / "missing.yaml")]) == 2
    assert "cannot read" in capsys.readouterr().err
    assert main(["fake-hardware", "--duration", "-1"]) == 2
    assert "--duration" in capsys.readouterr().err


def test_a_fault_during_calibration_holds_the_machine_for_the_rest_of_the_run():
    """The calibration run does not stop; the hardware station holds the last good command, and never jumps."""
    from pydrake.lcm import DrakeLcm
    from pydrake.systems.analysis import Simulator

    from spft_drake.alignment.hardware_run import build_lockstep_diagram

    scenario = load_alignment_scenario(
        overrides="calibration: {n_poses: 4, timing: {settle_time: 0.05, average_time: 0.05, max_speed: 0.08,"
        " max_angular_speed: 0.2}}"
    )
    diagram = build_lockstep_diagram(scenario, DrakeLcm("memq://"), with_loggers=False)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    diagram.GetInputPort("reenable").FixValue(context, [0.0])
    faults = diagram.GetInputPort("limb_faults")
    faults.FixValue(context, np.zeros(6))
    fake = diagram.GetSubsystemByName("fake_hardware")
    alignment = diagram.GetSubsystemByName("alignment")
    calibration = alignment.GetSubsystemByName("calibration_run")
    applied, planned = [], []
    for k in range(1, 151):
        t = k * 0.01
        if k == 60:
            faults.FixValue(context, [0, 0, 1.0, 0, 0, 0])  # a limb fault for 20 ms at 0.6 s
        elif k == 62:
            faults.FixValue(context, np.zeros(6))
        simulator.AdvanceTo(t)
        applied.append(fake.GetOutputPort("limb_length_command").Eval(fake.GetMyContextFromRoot(context)).copy())
        planned.append(
            calibration.GetOutputPort("limb_length_command").Eval(calibration.GetMyContextFromRoot(context)).copy()
        )
    applied, planned = np.array(applied), np.array(planned)
    # The calibration run drove the machine before the fault, and goes on planning a tour after it ...
    assert np.abs(applied[59] - applied[20]).max() > 1e-4
    assert np.abs(planned[-1] - planned[62]).max() > 1e-4
    # ... but the machine holds where it was, from the fault to the end: no jump once the data is good.
    np.testing.assert_array_equal(applied[61:], np.broadcast_to(applied[61], applied[61:].shape))
    assert np.abs(planned[-1] - applied[-1]).max() > 1e-4
    station = alignment.GetSubsystemByName("stewart_station")
    link = station.GetSubsystemByName("machine_link")
    assert link.is_holding(link.GetMyContextFromRoot(context))
