"""The Python systems' cost per step, this tree against a base commit, side by side in one run.

    .venv/bin/python benchmarks/bench_hot_path.py [--base REF] [--rounds 15] [--chunk 0.2] [--seconds 3]

Two worker processes, one importing the package from this checkout and one
from ``REF`` (exported with ``git archive`` to a temporary folder; default
``HEAD``, the last commit), build the same cases and advance them in turn,
round after round: the two trees see the same load on a shared machine.
The benchmark code is this tree's for both, so only the package differs.

Cases, at the scenario's 1 ms step with Meshcat off:

- "bare plant": the MultibodyPlant and SceneGraph holding the home pose.
- "station": ``MakeStewartStation`` holding it, nothing reading it (the
  sensors still sample every 1 ms).
- "station alone": the same with its two measured ports logged at 1 kHz, as
  in ``bench_closed_loop.py``.
- "closed loop, moving": the alignment diagram with a 110 N push through o1
  (``bench_closed_loop.py``'s case).

The table gives the median time per step of each; the ratios are the
medians of the per-round ratios (station / bare plant, moving / station
alone). Then each tree's profile of the moving loop (``bench_closed_loop.
python_profile``: each Python system's own callback time per step) and the
share of the step the Python systems take. Not a test: nothing is asserted.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
CASES = ("bare plant", "station", "station alone", "closed loop, moving")


def _cases() -> dict:
    from bench_closed_loop import _closed_loop, _station_alone
    from bench_station import _bare_plant, _station

    from spft_drake.alignment.calibration_first import design_calibrated
    from spft_drake.alignment.resolved_run import load_alignment_scenario

    scenario = design_calibrated(load_alignment_scenario(), Path(tempfile.mkdtemp()))
    return {
        "bare plant": lambda: _bare_plant(scenario.station),
        "station": lambda: _station(scenario.station),
        "station alone": lambda: _station_alone(scenario),
        "closed loop, moving": lambda: _closed_loop(scenario, 110.0),
    }, scenario


def worker(chunk: float, seconds: float) -> None:
    """Answer the parent on stdin/stdout: ``round`` -> {case: wall s of one chunk}, ``profile`` -> the table."""
    from bench_closed_loop import _closed_loop, python_profile
    from pydrake.systems.analysis import Simulator

    cases, scenario = _cases()
    simulators = {}
    for name, make in cases.items():
        simulator = Simulator(*make())
        simulator.Initialize()
        simulator.AdvanceTo(0.05)  # past the start-up transient
        simulators[name] = simulator
    for line in sys.stdin:
        if line.strip() == "round":
            times = {}
            for name, simulator in simulators.items():
                t = simulator.get_context().get_time()
                start = time.perf_counter()
                simulator.AdvanceTo(t + chunk)
                times[name] = time.perf_counter() - start
            print(json.dumps(times), flush=True)
        elif line.strip() == "profile":
            table, wall = python_profile(lambda: _closed_loop(scenario, 110.0), seconds)
            print(json.dumps({"table": table, "wall": wall}), flush=True)
        else:
            return


def _start(tree: Path, args) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tree), str(HERE)]))
    command = [sys.executable, str(Path(__file__).resolve()), "--worker", "--chunk", str(args.chunk)]
    command += ["--seconds", str(args.seconds)]
    return subprocess.Popen(command, cwd=tree, env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)


def _ask(process: subprocess.Popen, what: str) -> dict:
    process.stdin.write(what + "\n")
    process.stdin.flush()
    line = process.stdout.readline()
    if not line:
        raise SystemExit(f"a benchmark worker stopped (exit {process.wait()})")
    return json.loads(line)


def _export(ref: str, folder: Path) -> Path:
    """``ref``'s tree (the package and its data) in ``folder``, by ``git archive``."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", ref], check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
    return folder


def _report(rounds: list[dict], steps: float) -> dict:
    times = {name: np.array([r[name] for r in rounds]) for name in CASES}
    return {
        "us": {name: float(np.median(t)) / steps * 1e6 for name, t in times.items()},
        "station / bare": float(np.median(times["bare plant"] / times["station"])),
        "moving / station alone": float(np.median(times["station alone"] / times["closed loop, moving"])),
    }


def _print(base: dict, new: dict, profiles: dict) -> None:
    print(f"{'case (us per 1 ms step, medians)':<36}{'base':>9}{'this tree':>11}{'speed-up':>10}")
    for name in CASES:
        b, n = base["us"][name], new["us"][name]
        print(f"{name:<36}{b:>9.0f}{n:>11.0f}{b / n:>9.2f}x")
    for ratio in ("station / bare", "moving / station alone"):
        print(f"{'ratio ' + ratio + ' (speed)':<36}{base[ratio]:>9.2f}{new[ratio]:>11.2f}")
    print()
    print("the moving loop's Python systems: own callback time, and of it the time in Drake's Eval (us per step):")
    names = list(dict.fromkeys([*profiles["base"]["table"], *profiles["new"]["table"]]))
    print(f"{'system':<28}{'base':>8}{'Eval':>7}{'calls':>7}{'this tree':>11}{'Eval':>7}{'calls':>7}")
    for name in names:
        b = profiles["base"]["table"].get(name, (0.0, 0.0, 0.0))
        n = profiles["new"]["table"].get(name, (0.0, 0.0, 0.0))
        print(f"{name:<28}{b[0]:>8.1f}{b[2]:>7.1f}{b[1]:>7.2f}{n[0]:>11.1f}{n[2]:>7.1f}{n[1]:>7.2f}")
    totals = {key: sum(us for us, _, _ in p["table"].values()) for key, p in profiles.items()}
    evals = {key: sum(d for _, _, d in p["table"].values()) for key, p in profiles.items()}
    walls = {key: p["wall"] for key, p in profiles.items()}
    print(
        f"{'all Python systems':<28}{totals['base']:>8.1f}{evals['base']:>7.1f}{'':>7}"
        f"{totals['new']:>11.1f}{evals['new']:>7.1f}"
    )
    for label, part in (("their share of the step", totals), ("less Eval, share", None)):
        values = {k: (totals[k] - evals[k] if part is None else part[k]) / walls[k] for k in totals}
        print(f"{label:<28}{values['base']:>8.0%}{'':>14}{values['new']:>11.0%}")
    print(f"{'profiled step, us':<28}{walls['base']:>8.0f}{'':>14}{walls['new']:>11.0f}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", default="HEAD", help="the commit to compare with (default HEAD)")
    parser.add_argument("--rounds", type=int, default=15, help="interleaved rounds (default 15)")
    parser.add_argument("--chunk", type=float, default=0.2, help="simulated seconds per case and round (default 0.2)")
    parser.add_argument("--seconds", type=float, default=3.0, help="simulated seconds of each profile (default 3)")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        worker(args.chunk, args.seconds)
        return 0
    with tempfile.TemporaryDirectory() as folder:
        base_tree = _export(args.base, Path(folder))
        workers = {"base": _start(base_tree, args), "new": _start(ROOT, args)}
        rounds = {key: [] for key in workers}
        for _ in range(args.rounds):
            for key, process in workers.items():
                rounds[key].append(_ask(process, "round"))
        profiles = {key: _ask(process, "profile") for key, process in workers.items()}
        for process in workers.values():
            process.stdin.close()
            process.wait()
    steps = args.chunk / 1e-3
    print(f"base {args.base} against this tree: {args.rounds} interleaved rounds of {args.chunk:g} s per case")
    _print(_report(rounds["base"], steps), _report(rounds["new"], steps), profiles)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
