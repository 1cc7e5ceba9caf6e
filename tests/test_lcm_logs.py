"""LCM logs (lcm-logger's file format) of the machine link through the offline CLI."""

import math

import lcm
import numpy as np

from spft_drake.cli import main
from spft_drake.core.gravity import GravityModel, save_calibration
from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.core.wrench import limb_forces_for_wrench
from spft_drake.hardware.messages import command_message, status_message
from spft_drake.logio import read_log
from spft_drake.logs import calibrate_log

STATUS, COMMAND = "SPFT_STATUS", "SPFT_COMMAND"


def _write_lcm_log(path, geometry, poses, *, garble=(), channel=STATUS):
    """A log as lcm-logger writes it: statuses of the unloaded platform at poses, commands between them."""
    model = GravityModel(weight=geometry.platform.mass * geometry.gravity, barycenter=geometry.platform.barycenter)
    lengths = inverse_kinematics(geometry, poses)
    forces = limb_forces_for_wrench(geometry, poses, model.wrench(poses))
    log = lcm.EventLog(str(path), "w", overwrite=True)
    for k in range(len(poses)):
        data = status_message(1.0 + 1e-3 * k, k, lengths[k], forces[k]).encode()
        if k in garble:
            data = data[: len(data) // 2]
        log.write_event(int(2e9) + 1000 * k, channel, data)
        log.write_event(int(2e9) + 1000 * k + 10, COMMAND, command_message(1e-3 * k, k, lengths[k]).encode())
    log.close()
    return lengths, forces, model


def test_estimate_and_calibrate_read_an_lcm_log(tmp_path, geometry, rng, capsys):
    poses = geometry.sample_workspace(40, rng)
    path = tmp_path / "lcmlog-2026-12-17.00"  # lcm-logger's own naming: no extension
    lengths, forces, model = _write_lcm_log(path, geometry, poses, garble={7})
    log = read_log(path, allow_nonfinite=True)
    assert len(log) == 40 and log.nonfinite.tolist() == [k == 7 for k in range(40)]
    np.testing.assert_array_equal(log.lengths[~log.nonfinite], lengths[np.arange(40) != 7])
    assert log.t[0] == 1.0 and log.extra["status_sequence"][3] == "3" and log.extra["lcm_event"][1] == "3"

    cal = tmp_path / "cal.yaml"
    save_calibration(cal, model)
    out = tmp_path / "est.csv"
    assert main(["estimate", str(path), "--calibration", str(cal), "-o", str(out)]) == 0
    assert "40 rows: 39 ok; not ok: nonfinite 1" in capsys.readouterr().err
    rows = out.read_text().splitlines()
    assert rows[8].split(",")[13] == "nonfinite"  # the garbled event: a row with no readings
    # The unloaded platform, compensated with its own model: zero wrench.
    W = np.array([[float(c) for c in r.split(",")[7:13]] for i, r in enumerate(rows[1:]) if i != 7])
    assert np.abs(W).max() < 1e-8

    # Calibration needs every reading: the garbled event is named, file, row and channel.
    assert main(["calibrate", str(path), "-o", str(tmp_path / "c.yaml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{path}: row 8: field '{STATUS}': event 15 does not decode" in err[0]
    assert not (tmp_path / "c.yaml").exists()
    # Without it the log identifies the model it was made with.
    clean = tmp_path / "clean.lcm"
    _write_lcm_log(clean, geometry, poses)
    ident = calibrate_log(geometry, read_log(clean)).identification
    assert math.isclose(ident.model.weight, model.weight, rel_tol=1e-9)


def test_lcm_log_channel_comes_from_the_driver_file(tmp_path, geometry, rng, capsys):
    poses = geometry.sample_workspace(5, rng)
    path = tmp_path / "bus.lcm"
    _write_lcm_log(path, geometry, poses, channel="OTHER_STATUS")
    assert main(["estimate", str(path)]) == 2
    assert "no events on channel 'SPFT_STATUS'" in capsys.readouterr().err
    driver = tmp_path / "driver.yaml"
    driver.write_text("driver: {status_channel: OTHER_STATUS}\n")
    assert main(["estimate", str(path), "--driver", str(driver), "-o", str(tmp_path / "e.csv")]) == 0
    assert len((tmp_path / "e.csv").read_text().splitlines()) == 6
    # --format says what the name does not.
    other = tmp_path / "bus.bin"
    other.write_bytes(path.read_bytes())
    assert main(["estimate", str(other), "--format", "lcm", "--driver", str(driver)]) == 0
