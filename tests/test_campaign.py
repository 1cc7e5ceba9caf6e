"""The tolerance campaign on Dask (issue 14): the same answers on every engine, and the engine's faults.

A real Dask cluster is started here: a ``dask scheduler`` and two ``dask
worker`` processes on 127.0.0.1 (no nanny, so a worker is one process the
test can kill), stopped at the end of the module.
"""

import json
import logging
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from spft_drake.cli import main
from spft_drake.experiments.campaign import run_campaign
from spft_drake.experiments.scenario import load_experiment_scenario
from spft_drake.experiments.tolerance import ToleranceScenario, machine_rows, measure_machine, task_arguments

# Starts Dask clusters (a scheduler and workers on loopback ports): make test runs each file on one
# pytest-xdist worker (--dist loadfile), so one cluster at a time.
pytestmark = pytest.mark.sim

SCENARIO = Path(__file__).resolve().parents[1] / "diagrams" / "experiment_tolerance.yaml"
DASK = Path(sys.executable).with_name("dask")


def _quick(**changes) -> ToleranceScenario:
    import dataclasses

    scenario = load_experiment_scenario(ToleranceScenario, SCENARIO, quick=True)
    return dataclasses.replace(scenario, **changes)


def _arguments(scenario):
    return task_arguments(scenario)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """(address, worker processes) of a scheduler and two single-threaded workers on 127.0.0.1."""
    folder = tmp_path_factory.mktemp("dask")
    scheduler_file = folder / "scheduler.json"
    env = {k: v for k, v in os.environ.items() if k != "DASK_SCHEDULER_ADDRESS"}
    common = ["--no-dashboard"]
    scheduler = subprocess.Popen(
        [str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0", "--scheduler-file", str(scheduler_file)]
        + common,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    workers = []
    try:
        deadline = time.monotonic() + 60
        while not scheduler_file.exists() or not scheduler_file.read_text().strip():
            assert time.monotonic() < deadline, "the scheduler did not start"
            time.sleep(0.1)
        address = json.loads(scheduler_file.read_text())["address"]
        for _ in range(2):
            workers.append(
                subprocess.Popen(
                    [str(DASK), "worker", address, "--nthreads", "1", "--no-nanny", "--host", "127.0.0.1"] + common,
                    env=env,
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                )
            )
        from distributed import Client

        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        yield address, workers
    finally:
        # Workers first, at once (a worker told to stop may wait on its scheduler), then the scheduler.
        for p in workers:
            p.kill()
        scheduler.terminate()
        for p in [*workers, scheduler]:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


@pytest.fixture(scope="module")
def serial_results():
    scenario = _quick()
    arguments, labels = _arguments(scenario)
    run = run_campaign(measure_machine, arguments, labels, engine="serial")
    assert all(o.ok for o in run.outcomes)
    return scenario, [o.result for o in run.outcomes]


def _same(a: list, b: list) -> None:
    """Bit for bit: every number of every machine's result."""
    assert machine_rows(a) == machine_rows(b)
    for x, y in zip(a, b, strict=True):
        for kind in ("paper", "extended"):
            assert x[kind] == y[kind]


@pytest.mark.slow
def test_serial_local_cluster_and_a_running_cluster_give_the_same_results(serial_results, cluster):
    scenario, serial = serial_results
    arguments, labels = _arguments(scenario)
    local = run_campaign(measure_machine, arguments, labels, engine="local", workers=2, progress_bar=False)
    assert local.engine == "local" and local.workers == 2 and all(o.ok for o in local.outcomes)
    _same(serial, [o.result for o in local.outcomes])
    address, _ = cluster
    remote = run_campaign(measure_machine, arguments, labels, engine=address, progress_bar=False)
    assert remote.workers == 2 and all(o.ok for o in remote.outcomes)
    _same(serial, [o.result for o in remote.outcomes])


def test_the_results_are_physics_not_noise(serial_results):
    # The extended model (legs' weight, load-cell offsets) leaves less force error than the paper's on each
    # machine, loaded and unloaded; each machine's truth differs (seeded as-built draws).
    _, results = serial_results
    assert len({r["seed"] for r in results}) == len(results)
    assert len({tuple(r["leg_mass"]) for r in results}) == len(results)
    for r in results:
        assert r["extended"]["unloaded_force"] < r["paper"]["unloaded_force"]
        assert r["extended"]["loaded_force"] < r["paper"]["loaded_force"]


def test_a_killed_worker_has_its_task_rerun(serial_results, cluster):
    from distributed import Client

    scenario, serial = serial_results
    address, workers = cluster
    arguments, labels = _arguments(scenario)
    box = {}
    thread = threading.Thread(
        target=lambda: box.update(
            run=run_campaign(measure_machine, arguments, labels, engine=address, progress_bar=False)
        )
    )
    with Client(address, timeout="30s") as client:
        thread.start()
        # Kill a worker while it is running a task.
        deadline = time.monotonic() + 120
        victim = None
        while victim is None:
            assert time.monotonic() < deadline, "no task started"
            busy = [w for w, tasks in client.processing().items() if tasks]
            if busy:
                pids = client.run(os.getpid, workers=[busy[0]])
                time.sleep(0.5)  # well into the task
                victim = pids[busy[0]]
            time.sleep(0.05)
        os.kill(victim, signal.SIGKILL)
        thread.join(timeout=300)
    assert not thread.is_alive()
    run = box["run"]
    assert all(o.ok for o in run.outcomes)
    _same(serial, [o.result for o in run.outcomes])
    # A fresh worker for the tests that follow.
    workers.append(
        subprocess.Popen(
            [str(DASK), "worker", address, "--nthreads", "1", "--no-nanny", "--host", "127.0.0.1", "--no-dashboard"],
            env={k: v for k, v in os.environ.items() if k != "DASK_SCHEDULER_ADDRESS"},
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    )


def test_a_task_that_raises_is_reported_and_the_rest_written(cluster, tmp_path, capsys):
    address, _ = cluster
    out = tmp_path / "tolerance"
    code = main(
        ["experiment", "tolerance", "--quick", "--set", "fail_machine: 1", "--scheduler", address, "-o", str(out)]
    )
    assert code == 1
    err = capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    scenario = _quick()
    failed_seed = scenario.seed + 1
    assert [f["label"] for f in summary["failed"]] == [f"machine seed {failed_seed}"]
    assert "RuntimeError" in summary["failed"][0]["error"] and f"seed {failed_seed}" in err
    rows = (out / "machines.csv").read_text().strip().splitlines()
    assert len(rows) == 1 + scenario.machines - 1
    assert summary["completed"] == scenario.machines - 1
    assert (out / "summary.md").read_text().count("failed") >= 1


def test_the_command_writes_the_distribution(tmp_path, capsys, serial_results):
    scenario, serial = serial_results
    out = tmp_path / "tolerance"
    assert main(["experiment", "tolerance", "--quick", "--serial", "-o", str(out)]) == 0
    line = capsys.readouterr().out
    assert "tolerance:" in line and "within" in line
    summary = json.loads((out / "summary.json").read_text())
    for name in ("machines.csv", "tolerance.png", "summary.md"):
        assert (out / name).is_file()
    forces = sorted(max(r["paper"]["unloaded_force"], r["paper"]["loaded_force"]) for r in serial)
    assert summary["models"]["paper"]["worst_force"]["median"] == pytest.approx(float(np.median(forces)))
    target = scenario.targets.force
    assert summary["headline"]["paper_within_force_target"] == pytest.approx(np.mean(np.array(forces) <= target))


def test_an_unreachable_scheduler_is_one_line(tmp_path, capsys):
    code = main(["experiment", "tolerance", "--quick", "--scheduler", "tcp://127.0.0.1:9", "-o", str(tmp_path / "x")])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "scheduler" in err and "Traceback" not in err
    assert not (tmp_path / "x").exists()


def test_a_local_campaign_with_its_progress_bar_ends_without_a_logged_traceback(capfd, caplog):
    # The scheduler logged the progress bar's feed, cancelled when the cluster closed, as an error
    # with its traceback (on stderr in the commands; pytest catches the log records).
    with caplog.at_level(logging.ERROR, logger="distributed"):
        run = run_campaign(abs, [-1.0, 2.0, -3.0], ["a", "b", "c"], engine="local", workers=1, progress_bar=True)
    assert [o.result for o in run.outcomes] == [1.0, 2.0, 3.0]
    assert "100% Completed" in capfd.readouterr().err
    assert [r for r in caplog.records if r.levelno >= logging.ERROR] == []
