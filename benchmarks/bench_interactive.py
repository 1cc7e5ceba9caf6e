"""The pace the interactive session can hold (issue 16), against the demo's loop with its simulated operator.

    .venv/bin/python benchmarks/bench_interactive.py [--seconds 10] [--rounds 3] [--no-browser]

Every case simulates ``--seconds`` of the demo scenario with the design
data's gravity model (no calibration tour), free-running (no real-time
pacing), with a live Meshcat drawing it:

- "demo loop, simulated operator" (the baseline): ``build_alignment_diagram``
  with the simulated operator pushing the component to its target.
- "interactive, keys": ``run_interactive`` with a scripted person pressing
  +x and -x in turn (injected into Meshcat as the browser would send them),
  so the platform moves the whole time.
- "interactive, keys, Chromium watching": the same with a headless Chromium
  (Debian's, through Selenium) drawing the page, as a person's browser
  would on the same machine (on this 2-core VM it competes for the CPU).

The figure is x real time (simulated / wall seconds); the best of
``--rounds`` per case, and its ratio to the baseline. What ``spft simulate
--interactive`` holds is min(1, that figure) at its default
``realtime_rate: 1``: the figure is its margin. Not a test.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import msgpack
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator

from spft_drake.alignment.builder import build_alignment_diagram
from spft_drake.alignment.calibration_first import design_calibrated
from spft_drake.alignment.interactive import run_interactive
from spft_drake.alignment.resolved_run import load_alignment_scenario
from spft_drake.browser import headless_chromium
from spft_drake.systems.interactive_operator import PUSH_KEYS


def _scenario(folder: Path):
    return design_calibrated(load_alignment_scenario(overrides="interactive: {realtime_rate: 100.0}"), folder)


def demo_loop(scenario, seconds: float) -> float:
    meshcat = Meshcat()
    simulator = Simulator(build_alignment_diagram(scenario, meshcat=meshcat))
    simulator.Initialize()
    wall = time.perf_counter()
    simulator.AdvanceTo(seconds)
    return seconds / (time.perf_counter() - wall)


def interactive(scenario, seconds: float, browser=None) -> float:
    meshcat = Meshcat()
    plus, minus = PUSH_KEYS[0][0], PUSH_KEYS[1][0]

    def on_chunk(t):
        if browser is not None and t == 0.0:
            browser.get(meshcat.web_url())
        # +x for 2 s, -x for 2 s, and so on: a keydown every 0.1 s, as a held key repeats.
        if round(t / 0.05) % 2 == 0:
            label = plus if int(t / 2.0) % 2 == 0 else minus
            meshcat._InjectWebsocketMessage(message=msgpack.packb({"type": "button", "name": label}))
        return False

    result = run_interactive(scenario, meshcat, duration=seconds, on_chunk=on_chunk, progress=None)
    return result.summary["real_time_factor"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per case (default: 10)")
    parser.add_argument("--rounds", type=int, default=3, help="rounds; each case keeps its best (default: 3)")
    parser.add_argument("--no-browser", action="store_true", help="leave out the Chromium case")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        scenario = _scenario(Path(folder))
        browser = None if args.no_browser else headless_chromium()
        cases = {
            "demo loop, simulated operator (baseline)": lambda: demo_loop(scenario, args.seconds),
            "interactive, keys": lambda: interactive(scenario, args.seconds),
        }
        if browser is not None:
            cases["interactive, keys, Chromium watching"] = lambda: interactive(scenario, args.seconds, browser)
        best = dict.fromkeys(cases, 0.0)
        try:
            for _ in range(args.rounds):
                for name, run in cases.items():
                    best[name] = max(best[name], run())
        finally:
            if browser is not None:
                browser.quit()
    base = best["demo loop, simulated operator (baseline)"]
    print(f"{args.seconds:g} s simulated per case, best of {args.rounds} rounds, free-running, Meshcat live")
    print(f"{'case':44s} {'x real time':>12s} {'vs baseline':>12s}")
    for name, pace in best.items():
        print(f"{name:44s} {pace:12.2f} {pace / base:12.2f}")
    print("spft simulate --interactive holds min(1, the figure) at realtime_rate 1: the figure is its margin")


if __name__ == "__main__":
    main()
