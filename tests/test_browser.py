"""The interactive session and the replay in a real browser: headless Chromium driven by Selenium.

``spft simulate --interactive`` runs as a person runs it (a subprocess,
ended by Ctrl-C); the test opens the address it prints, moves a slider,
presses keys and clicks buttons in the page, then reads the session's own
logs: a push below the threshold moves nothing, a key push moves the
platform along its axis, the stop button stops it. The replay that
``make demo`` writes is opened too and must draw the model.

Needs Debian's ``chromium`` and ``chromium-driver`` (``make test`` installs
them where it can; the README says how otherwise).
"""

import json
import math
import os
import queue
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from spft_drake.browser import headless_chromium, missing_browser

# Drives Chromium. The interactive sessions pace to the wall clock (realtime) and time their presses by the
# session's own simulated clock, so a loaded machine slows them without changing what they check. make test
# runs each file on one pytest-xdist worker (--dist loadfile): one Chromium and one session at a time.
pytestmark = [pytest.mark.sim, pytest.mark.browser]

SPFT = Path(sys.executable).with_name("spft")

#: The scenario's thresholds and key push (diagrams/alignment.yaml, InteractiveConfig defaults).
FORCE_THRESHOLD = 60.0
KEY_FORCE = 100.0
BELOW_THRESHOLD = 40.0


@pytest.fixture(scope="module")
def browser():
    missing = missing_browser()
    assert not missing, (
        f"the browser tests need Debian's chromium and chromium-driver ({', '.join(missing)} missing):"
        " `make test` installs them as root; else apt-get install chromium chromium-driver"
    )
    # A small window: Chromium draws the scene in software every frame, and the sessions here share the
    # machine with the rest of the suite (one press-and-stop session: 14 s of Chromium's CPU at 960 x 640,
    # 10 s at 480 x 320). 500 pixels is the narrowest window headless Chromium draws.
    driver = headless_chromium(window=(500, 320))
    # Meshcat draws a frame per requestAnimationFrame (60 a second); 10 a second show the same scene
    # (the three tests: 29 s of Chromium's CPU, against 44 s at 60 a second in a 560 x 360 window).
    throttle = "window.requestAnimationFrame = (draw) => window.setTimeout(() => draw(performance.now()), 100);"
    driver.execute_cdp_cmd("Page.addScriptToEvaluateOnNewDocument", {"source": throttle})
    yield driver
    driver.quit()


class _Session:
    """``spft simulate --interactive`` in a subprocess, its stdout read on a thread."""

    def __init__(self, out: Path):
        env = dict(os.environ, PYTHONWARNINGS="error")
        self.process = subprocess.Popen(
            # A status line every 0.1 simulated s: the test paces itself by the session's own clock, so the
            # session may run as fast as the machine lets it (up to 3x real time) and check the same.
            [str(SPFT), "simulate", "--interactive", "--no-calibration", "--duration", "120", "-o", str(out)]
            + ["--set", "interactive: {report_period: 0.1, realtime_rate: 3.0}"],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env=env,
        )
        self.lines: queue.Queue[str] = queue.Queue()
        self.text: list[str] = []
        #: The simulated time of the latest line that gave one, s.
        self.simulated = 0.0
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.process.stdout:
            self.text.append(line)
            self.lines.put(line)
            clock = re.match(r"\s*t =\s*([0-9.]+) s", line)
            if clock:
                self.simulated = float(clock.group(1))

    def wait_simulated(self, seconds: float, timeout: float = 120.0) -> None:
        """Wait until the session has simulated ``seconds`` more (a loaded machine runs it slower than real time)."""
        until, deadline = self.simulated + seconds, time.monotonic() + timeout
        while self.simulated < until - 1e-9:
            assert self.process.poll() is None and time.monotonic() < deadline, "".join(self.text)
            time.sleep(0.05)

    def address(self, timeout: float = 60.0) -> str:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                line = self.lines.get(timeout=1.0)
            except queue.Empty:
                assert self.process.poll() is None, "".join(self.text)
                continue
            if " open http" in line:
                return line.split(" open ", 1)[1].split()[0]
        raise AssertionError("the session printed no address:\n" + "".join(self.text))

    def end(self) -> int:
        self.process.send_signal(signal.SIGINT)
        try:
            return self.process.wait(timeout=60)
        finally:
            if self.process.poll() is None:
                self.process.kill()
            self.process.stdout.close()


_FIND_CONTROL = """
for (const name of document.querySelectorAll('.property-name')) {
  if (name.textContent === arguments[0]) { return name.parentElement; }
}
return null;
"""


# Element clicks through WebDriver wait for the page to settle, which a page that draws every
# frame in software does only now and then (5 s a click here): the controls are worked by
# events dispatched in the page, as the browser dispatches a user's.
_CLICK_CONTROL = _FIND_CONTROL.replace("return name.parentElement;", "name.closest('li').click(); return true;")
_TYPE_INTO_SLIDER = _FIND_CONTROL.replace(
    "return name.parentElement;",
    "const field = name.closest('li').querySelector('input');"
    " field.value = arguments[1]; field.dispatchEvent(new Event('change')); field.blur(); return true;",
)


def _wait_for_control(driver, label: str, timeout: float = 60.0):
    deadline = time.monotonic() + timeout
    while driver.execute_script(_FIND_CONTROL, label) is None:
        assert time.monotonic() < deadline, f"no control {label!r} in the page after {timeout} s"
        time.sleep(0.2)


def _set_slider(driver, label: str, value: float):
    """Type a value into a slider's field, as a person does (the field's change event)."""
    assert driver.execute_script(_TYPE_INTO_SLIDER, label, f"{value:g}"), f"no slider {label!r} in the page"


def _press_for(driver, session: _Session, key: str, seconds: float, every: float = 0.05):
    """Hold ``key`` (its repeats, every ``every`` s: well within ``key_hold`` at 3x) for ``seconds`` simulated.

    At 3x real time a repeat every 0.05 s wall is 0.15 s simulated, against a 0.5 s ``key_hold``: the
    hold survives a Selenium round trip of up to about 0.1 s more on a loaded machine (at 0.1 s it did not).
    """
    from selenium.webdriver.common.action_chains import ActionChains

    until = session.simulated + seconds
    while session.simulated < until:
        assert session.process.poll() is None, "".join(session.text)
        ActionChains(driver).send_keys(key).perform()
        time.sleep(every)


def _click(driver, label: str):
    assert driver.execute_script(_CLICK_CONTROL, label), f"no button {label!r} in the page"
    print("clicked", label, time.monotonic())


@pytest.mark.slow
@pytest.mark.realtime
def test_a_person_pushes_below_and_above_the_threshold_and_stops_it(browser, tmp_path):
    from spft_drake.systems.interactive_operator import PUSH_SLIDERS, REENABLE_BUTTON, STOP_BUTTON

    started = time.monotonic()
    session = _Session(tmp_path / "session")
    try:
        browser.get(session.address())
        _wait_for_control(browser, STOP_BUTTON[0])
        browser.execute_script("document.querySelector('.close-button').click()")  # "Open Controls"
        # 1. A steady push below the threshold, from the slider.
        _set_slider(browser, PUSH_SLIDERS[0], BELOW_THRESHOLD)
        session.wait_simulated(2.0)
        _set_slider(browser, PUSH_SLIDERS[0], 0.0)
        session.wait_simulated(0.5)
        # 2. Key D: push +x.
        _press_for(browser, session, "d", 2.0)
        session.wait_simulated(1.0)
        # 3. The stop button, then D again: nothing may move.
        _click(browser, STOP_BUTTON[0])
        _press_for(browser, session, "d", 1.5)
        session.wait_simulated(0.8)
        # 4. Re-enable, then key A: push -x.
        _click(browser, REENABLE_BUTTON[0])
        _press_for(browser, session, "a", 1.5)
        session.wait_simulated(1.0)
    finally:
        code = session.end()
    took = time.monotonic() - started
    output = "".join(session.text)
    assert code == 0, output
    log = np.genfromtxt(tmp_path / "session" / "session_log.csv", delimiter=",", names=True)
    summary = json.loads((tmp_path / "session" / "summary.json").read_text())
    fx = np.asarray(log["push_Fx"])
    other = np.abs(np.column_stack([log[f"push_{c}"] for c in ("Fy", "Fz", "Mx", "My", "Mz")])).max(axis=1)
    sx = np.asarray(log["setpoint_x"])
    setpoint = np.column_stack([log[f"setpoint_{c}"] for c in ("x", "y", "z")])
    stop = np.asarray(log["protective_stop"]) > 0.5
    request = np.asarray(log["stop_request"]) > 0.5

    # 1. Below the threshold: the push reached the station, the intention stayed idle, nothing moved.
    below = np.flatnonzero(np.isclose(fx, BELOW_THRESHOLD) & (other == 0))
    assert below.size > 100, f"the slider's push never arrived ({below.size} rows at {BELOW_THRESHOLD} N)\n{output}"
    span = slice(below[0], below[-1] + 100)  # and 0.5 s after it
    assert np.all(np.asarray(log["motion"])[span] == 0)
    assert np.ptp(setpoint[span], axis=0).max() == 0.0
    true_x = np.asarray(log["x"])
    assert np.ptp(true_x[span]) < 0.2e-3  # the legs' sag under 40 N, nothing more

    # 2. Key D: +x only, by millimetres, before any stop.
    first_stop = np.flatnonzero(request)[0]
    pushing = np.flatnonzero(np.isclose(fx, KEY_FORCE) & (other == 0))
    before_stop = pushing[pushing < first_stop]
    assert before_stop.size > 100
    moved = setpoint[first_stop] - setpoint[before_stop[0]]
    assert moved[0] > 5e-3, moved
    # Off-axis: the compensated wrench's noise (a few N of the cells' noise, low-passed, against the key's
    # 100 N) steers the set-point by a few percent; 1.7 % and 2.1 % seen on two runs.
    assert np.abs(moved[1:]).max() < 0.05 * moved[0], moved
    assert true_x[first_stop] - true_x[before_stop[0]] > 4e-3

    # 3. The stop: the controller stops within a control period and holds while D is pressed again.
    assert stop[first_stop : first_stop + 3].any()
    cleared = first_stop + np.flatnonzero(~request[first_stop:])[0]
    during = pushing[(pushing > first_stop) & (pushing < cleared)]
    assert during.size > 50, "the keys pressed during the stop did not push"
    at_rest = first_stop + 40  # 0.2 s to brake from any speed
    assert np.ptp(sx[at_rest:cleared]) < 1e-9
    assert summary["stops"] and summary["stops"][0]["cause"] == "stop button"

    # 4. After re-enable, key A moves it back. (Pressed right after the click, its push can reach the log in
    # the very sample at which the stop request clears: not during the stop.)
    back = np.flatnonzero(np.isclose(fx, -KEY_FORCE) & (other == 0))
    assert back.size > 50 and back[0] >= cleared
    assert sx[-1] < sx[back[0]] - 3e-3
    assert summary["faults"] == []
    print(f"browser session: {took:.1f} s wall, real-time factor {summary['real_time_factor']:.2f}")


@pytest.mark.slow
@pytest.mark.realtime
def test_each_key_pushes_the_component_along_its_axis_and_twists_it_about_the_pivot(browser, tmp_path):
    """Every push key moves the handle (the operator point) along its axis of P, no turn; every twist
    key turns the component about its axis, the handle (the pivot) staying put."""
    from spft_drake.alignment.resolved_run import load_alignment_scenario
    from spft_drake.core.kinematics import rotation_matrix
    from spft_drake.core.operator_model import pose_error
    from spft_drake.systems.interactive_operator import PUSH_KEYS, STOP_BUTTON

    handle = np.array(load_alignment_scenario().operator.handle_point)
    session = _Session(tmp_path / "session")
    try:
        browser.get(session.address())
        _wait_for_control(browser, STOP_BUTTON[0])
        browser.execute_script("document.querySelector('.close-button').click()")  # "Open Controls"
        session.wait_simulated(1.0)
        for _, code, _, _ in PUSH_KEYS:
            _press_for(browser, session, code.removeprefix("Key").lower(), 0.6)
            session.wait_simulated(1.3)  # let go: the platform comes to rest before the next key
    finally:
        code = session.end()
    output = "".join(session.text)
    assert code == 0, output
    log = np.genfromtxt(tmp_path / "session" / "session_log.csv", delimiter=",", names=True)
    push = np.column_stack([log[f"push_{c}"] for c in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")])
    pose = np.column_stack([log[c] for c in ("x", "y", "z", "alpha", "beta", "gamma")])
    pressed = np.abs(push).max(axis=1) > 0
    starts = np.flatnonzero(pressed & ~np.r_[False, pressed[:-1]])
    ends = np.flatnonzero(pressed & ~np.r_[pressed[1:], False])
    # A held key's repeats may reach the page with a gap: the pieces of one key's push are one push.
    same = [k for k in range(1, len(starts)) if np.array_equal(push[starts[k]], push[starts[k - 1]])]
    starts, ends = np.delete(starts, same), np.delete(ends, [k - 1 for k in same])
    assert len(starts) == len(PUSH_KEYS), f"{len(starts)} pushes seen for {len(PUSH_KEYS)} keys\n{output}"
    for (label, _, axis, sign), a, b in zip(PUSH_KEYS, starts, ends, strict=True):
        key_axis = np.flatnonzero(push[a])
        assert key_axis.tolist() == [axis] and np.sign(push[a, axis]) == sign, label
        rest = min(b + 200, len(pose) - 1)  # 1 s after the key: at rest
        q0, q1 = pose[a], pose[rest]
        R0 = rotation_matrix(q0[3:])
        moved = q1[:3] + rotation_matrix(q1[3:]) @ handle - (q0[:3] + R0 @ handle)
        turned = np.linalg.norm(pose_error(q0, q1)[1])
        unit = np.zeros(3)
        unit[axis % 3] = sign
        if axis < 3:  # a push: the handle along the key's axis of P, the component not turned
            assert np.linalg.norm(moved) > 2e-3, (label, moved)
            along = R0 @ unit
            assert np.linalg.norm(moved - moved.dot(along) * along) < 0.05 * moved.dot(along), (label, moved)
            assert math.degrees(turned) < 0.02, (label, math.degrees(turned))
        else:  # a twist: turned about the key's axis, the handle (the pivot) where it was
            assert math.degrees(turned) > 0.5, (label, math.degrees(turned))
            rotation = pose_error(q0, q1)[1]
            assert rotation.dot(R0 @ unit) > 0.95 * turned, (label, rotation)
            assert np.linalg.norm(moved) / math.degrees(turned) < 0.1e-3, (label, moved, math.degrees(turned))


def _screenshot(driver, url: str, timeout: float = 8.0) -> np.ndarray:
    """The page at ``url`` once it has drawn: not one colour, and two screenshots 0.5 s apart the same."""
    from io import BytesIO

    from PIL import Image

    def shot():
        return np.asarray(Image.open(BytesIO(driver.get_screenshot_as_png())).convert("RGB"), dtype=int)

    driver.get(url)
    start = time.monotonic()
    time.sleep(1.0)
    last = shot()
    while True:
        time.sleep(0.5)
        now = shot()
        if (np.ptp(now) > 0 and np.array_equal(now, last)) or time.monotonic() - start > timeout:
            return now
        last = now


@pytest.mark.slow
def test_the_demo_replay_draws_the_model(browser, tmp_path):
    from pydrake.geometry import Meshcat

    from spft_drake.alignment.calibration_first import design_calibrated
    from spft_drake.alignment.resolved_run import load_alignment_scenario
    from spft_drake.alignment.simulate import simulate

    # The replay make demo writes (the same code path), of a short run.
    scenario = design_calibrated(load_alignment_scenario(overrides="{max_alignment_time: 0.5}"), tmp_path)
    result = simulate(scenario, output_dir=tmp_path / "demo", progress=None)
    replay = result.outputs["replay"]
    blank = tmp_path / "blank.html"
    blank.write_text(Meshcat().StaticHtml())
    drawn = _screenshot(browser, replay.resolve().as_uri())
    empty = _screenshot(browser, blank.resolve().as_uri())
    assert drawn.shape == empty.shape
    changed = np.abs(drawn - empty).max(axis=2) > 40
    # The platform, the legs and the component cover a good part of the default view.
    assert changed.mean() > 0.02, f"the replay drew {changed.mean():.2%} of the page"
    # The component (red) and the legs' cylinders (blue) are there; an empty page has neither.
    red = (drawn[..., 0] > 150) & (drawn[..., 1] < 100) & (drawn[..., 2] < 100)
    blue = (drawn[..., 2] > 100) & (drawn[..., 0] < 60) & (drawn[..., 1] < 90)
    assert red.mean() > 0.005 and blue.mean() > 0.001, (red.mean(), blue.mean())
    # (the empty page's red is the world frame's x axis: a line)
    assert ((empty[..., 0] > 150) & (empty[..., 1] < 100) & (empty[..., 2] < 100)).mean() < 0.001
    # ... and an empty page drawn twice is the same page (the comparison can tell).
    again = _screenshot(browser, blank.resolve().as_uri())
    assert (np.abs(again - empty).max(axis=2) > 40).mean() < 0.002
