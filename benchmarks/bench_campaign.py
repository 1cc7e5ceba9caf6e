"""The tolerance campaign on 2 local Dask workers against serial, and the per-task overhead.

    .venv/bin/python benchmarks/bench_campaign.py [--machines 6] [--workers 2] [--quick]

Runs the same campaign (``diagrams/experiment_tolerance.yaml`` with
``--machines`` machines: each task the full calibration and held-out check,
about 20 s; ``--quick``: its quick settings, about 3 s) twice, side by side in
this process:

- the baseline: ``--serial``, one machine after the other;
- ``run_campaign(..., engine="local")``: an embedded ``LocalCluster`` of
  ``--workers`` single-threaded worker processes, timed with its start and
  stop (what a user waits for) and without them.

It checks the two give the same numbers, prints the speed-up, and the
engine's own cost per task: the mean round trip of ``--overhead-tasks``
trivial tasks on the running cluster. Not a test: it asserts nothing about
time. Target of issue 14 on a 2-core machine: a speed-up of at least 1.8.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _noop(x):
    return x


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--machines", type=int, default=6)
    parser.add_argument("--quick", action="store_true", help="the scenario's quick settings (3 s tasks)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--overhead-tasks", type=int, default=200)
    args = parser.parse_args()

    from distributed import Client, LocalCluster

    from spft_drake.experiments.campaign import run_campaign
    from spft_drake.experiments.scenario import load_experiment_scenario
    from spft_drake.experiments.tolerance import ToleranceScenario, machine_rows, measure_machine, task_arguments

    scenario = load_experiment_scenario(
        ToleranceScenario, ROOT / "diagrams" / "experiment_tolerance.yaml", quick=args.quick
    )
    scenario = dataclasses.replace(scenario, machines=args.machines)
    arguments, labels = task_arguments(scenario)

    t0 = time.perf_counter()
    serial = run_campaign(measure_machine, arguments, labels, engine="serial")
    t_serial = time.perf_counter() - t0

    t0 = time.perf_counter()
    with (
        LocalCluster(
            n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=":0", silence_logs=40
        ) as cluster,
        Client(cluster) as client,
    ):
        t_start = time.perf_counter() - t0
        address = cluster.scheduler_address
        t1 = time.perf_counter()
        parallel = run_campaign(measure_machine, arguments, labels, engine=address, progress_bar=False)
        t_parallel = time.perf_counter() - t1
        # The engine's own cost per task: trivial tasks, one at a time and all at once.
        t1 = time.perf_counter()
        for i in range(20):
            client.submit(_noop, i, pure=False).result()
        round_trip = (time.perf_counter() - t1) / 20
        t1 = time.perf_counter()
        client.gather(client.map(_noop, range(args.overhead_tasks), pure=False))
        per_task = (time.perf_counter() - t1) / args.overhead_tasks

    same = machine_rows([o.result for o in serial.outcomes]) == machine_rows([o.result for o in parallel.outcomes])
    task_time = sum(o.result["wall_time"] for o in serial.outcomes) / args.machines
    settings = "--quick settings" if args.quick else "full settings"
    print(f"tolerance campaign, {args.machines} machines ({settings}), {os.cpu_count()} cores")
    print(f"  serial (baseline)                 {t_serial:7.1f} s   ({task_time:.2f} s per machine)")
    print(
        f"  {args.workers} local workers, campaign        {t_parallel:7.1f} s   speed-up {t_serial / t_parallel:.2f}x"
    )
    print(
        f"  ... with the cluster's start        {t_start + t_parallel:7.1f} s   speed-up"
        f" {t_serial / (t_start + t_parallel):.2f}x (start {t_start:.1f} s)"
    )
    print(f"  per-task overhead: {1e3 * round_trip:.1f} ms round trip, {1e3 * per_task:.2f} ms per task in a batch")
    print(f"  same results bit for bit: {same}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
