"""The interactive session without a browser: its pushes through the whole chain, "calibrate now", its outputs.

The browser's messages are injected into Meshcat between chunks (``on_chunk``),
as its websocket would deliver them; ``tests/test_browser.py`` does the same
through a real browser.
"""

import json

import msgpack
import numpy as np
import pytest
from pydrake.geometry import Meshcat

from spft_drake.alignment.calibration_first import design_calibrated
from spft_drake.alignment.interactive import GHOST_PATH, PACE_SLIDER, run_interactive
from spft_drake.alignment.resolved_run import load_alignment_scenario, resolve_run
from spft_drake.cli import main
from spft_drake.core.gravity import load_calibration
from spft_drake.systems.interactive_operator import CALIBRATE_BUTTON, PUSH_KEYS, PUSH_SLIDERS

pytestmark = pytest.mark.sim

# As fast as the machine goes: the tests need no wall clock.
FAST = "interactive: {realtime_rate: 100.0}"


def _inject(meshcat, message):
    meshcat._InjectWebsocketMessage(message=msgpack.packb(message))


def _script(meshcat, events):
    """An ``on_chunk`` that sends each (time, message) once the session reaches it."""
    pending = sorted(events, key=lambda e: e[0])

    def on_chunk(t):
        while pending and pending[0][0] <= t + 1e-9:
            _inject(meshcat, pending.pop(0)[1])
        return False

    return on_chunk


def _window(logs, name, t0, t1):
    t, v = logs[name]
    return v[(t >= t0) & (t < t1)]


def test_a_slider_push_goes_through_the_station_and_the_estimator_and_moves_the_platform(tmp_path):
    scenario = design_calibrated(load_alignment_scenario(overrides=FAST), tmp_path)
    meshcat = Meshcat()
    push = np.array([100.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    events = [(0.5, {"type": "slider", "name": PUSH_SLIDERS[0], "value": push[0]})]
    events.append((2.5, {"type": "slider", "name": PUSH_SLIDERS[0], "value": 0.0}))
    result = run_interactive(
        scenario, meshcat, output_dir=tmp_path / "out", duration=3.5, on_chunk=_script(meshcat, events), progress=None
    )
    logs = result.logs
    # The station applies it at the handle: at o1, in P, F and the moment of F about o1 (closed form).
    handle = np.asarray(scenario.operator.handle_point)
    expected = np.concatenate([push[:3], np.cross(handle, push[:3])])
    true = _window(logs, "wrench_true", 1.0, 2.5)
    np.testing.assert_allclose(true, np.broadcast_to(expected, true.shape), atol=0.5)  # P turns a little
    # The estimator sees it (low-passed, after the filter settles) and the platform follows along +x of P.
    seen = _window(logs, "wrench_estimated", 1.5, 2.5).mean(axis=0)
    assert np.linalg.norm(seen[:3] - push[:3]) < 5.0, seen
    q = logs["pose_setpoint"][1]
    moved = q[-1, :3] - q[0, :3]
    assert moved[0] > 5e-3 and np.abs(moved[1:]).max() < 0.02 * moved[0], moved
    # Drawn: the target ghost, the pace readout; written: the run.
    assert meshcat.HasPath(GHOST_PATH) and PACE_SLIDER in meshcat.GetSliderNames()
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["push_peak_force_N"] == pytest.approx(100.0)
    assert summary["interactive"] and summary["ended_by"] == "duration" and summary["faults"] == []
    assert {"limb_log", "loop_log", "session_log", "ros2_bag", "summary"} <= set(result.outputs)
    from spft_drake.logio import read_log

    limb, bag = read_log(result.outputs["limb_log"]), read_log(result.outputs["ros2_bag"])
    np.testing.assert_array_equal(bag.lengths, limb.lengths)
    np.testing.assert_array_equal(bag.forces, limb.forces)


@pytest.mark.slow
def test_calibrate_now_replaces_a_wrong_model_and_hands_back_where_it_stood(tmp_path):
    base = load_alignment_scenario(overrides=FAST + "\ncalibration: {n_poses: 8}")
    right = design_calibrated(base, tmp_path)
    # A model 30 N too light (a part of the load not in the file): a phantom push below the threshold.
    model = load_calibration(right.calibration.file, resolve_run(right).machine.nominal)
    wrong = tmp_path / "wrong.yaml"
    text = (
        (tmp_path / "calibration.yaml")
        .read_text()
        .replace(f"weight: {model.weight!r}", f"weight: {model.weight - 30.0!r}")
    )
    assert text != (tmp_path / "calibration.yaml").read_text()
    wrong.write_text(text)
    scenario = load_alignment_scenario(overrides=FAST + f"\ncalibration: {{run: false, n_poses: 8, file: {wrong}}}")
    meshcat = Meshcat()
    key = PUSH_KEYS[0][0]
    events = [(0.5 + 0.1 * k, {"type": "button", "name": key}) for k in range(8)]  # push +x for ~1.2 s
    events.append((1.0, {"type": "button", "name": CALIBRATE_BUTTON[0]}))  # while moving: it waits
    # The 8-pose calibration takes about 23 s of it; the checks read up to 3 s after it is done.
    result = run_interactive(
        scenario, meshcat, output_dir=None, duration=30.0, on_chunk=_script(meshcat, events), progress=None
    )
    (calibration,) = result.summary["calibrations"]
    assert calibration["done_s"] + 3.0 < 30.0, calibration
    assert calibration["requested_s"] > 1.5  # started once the platform was at rest
    assert calibration["weight_N"] == pytest.approx(model.weight, rel=0.05)  # 8 poses: w and the legs trade off
    logs = result.logs
    start, done = calibration["requested_s"], calibration["done_s"]
    # The phantom force before (at rest, hands off, before the push), gone after.
    before = _window(logs, "wrench_estimated", 0.1, 0.5).mean(axis=0)
    after = _window(logs, "wrench_estimated", done + 1.0, done + 3.0).mean(axis=0)
    assert 20.0 < np.linalg.norm(before[:3]) < 40.0, before
    assert np.linalg.norm(after[:3]) < 5.0, after
    # The controller held its set-point throughout; the platform is back where it stood.
    t, setpoint = logs["pose_setpoint"]
    held = setpoint[(t >= start) & (t <= done + 3.0)]
    assert np.ptp(held, axis=0).max() == 0.0
    t, q = logs["pose_true"]
    np.testing.assert_allclose(q[np.searchsorted(t, done + 2.0)], q[np.searchsorted(t, start - 0.01)], atol=1e-4)
    assert not result.summary["faults"]


def test_calibrate_now_without_the_hand_over_is_refused(geometry):
    from spft_drake.systems.calibration_run import CalibrationRun

    run = CalibrationRun(geometry)
    with pytest.raises(ValueError, match="command_reference"):
        run.restart(run.CreateDefaultContext(), final_pose=geometry.home_pose, command_reference=np.zeros(6))


def test_the_cli_refuses_interactive_with_hardware_and_bad_options(capsys):
    assert main(["simulate", "--interactive", "--hardware"]) == 2
    assert "--interactive" in capsys.readouterr().err
    assert main(["simulate", "--duration", "3"]) == 2
    assert "--interactive" in capsys.readouterr().err
    assert main(["simulate", "--interactive", "--duration", "-1"]) == 2
    assert "--duration" in capsys.readouterr().err
    assert main(["simulate", "--interactive", "--port", "70000"]) == 2
    assert "--port" in capsys.readouterr().err
    assert main(["simulate", "--interactive", "--set", "{interactive: {reenable_pulse: 0.001}}"]) == 2
    assert "interactive.reenable_pulse" in capsys.readouterr().err
