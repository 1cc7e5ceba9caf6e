"""Campaigns: many independent tasks (one as-built machine each), run serially or on Dask.

``run_campaign(task, arguments, engine=...)`` calls ``task(argument)`` for
each argument and returns one ``TaskOutcome`` per argument, in their order:

- ``engine="serial"``: in this process, one after the other;
- ``engine="local"`` (the default of the commands): an embedded
  ``distributed.LocalCluster`` with one single-threaded worker process per
  core, started and stopped around the campaign (no set-up for the user);
- ``engine="tcp://HOST:PORT"``: an existing Dask scheduler (``dask scheduler``
  and ``dask worker`` processes started by the user; ``DASK_SCHEDULER_ADDRESS``
  is read by the commands when no ``--scheduler`` is given).

Why Dask distributed: it is the field's well-kept library for exactly this
(a scheduler that hands tasks to worker processes on one machine or many,
retries the tasks of a worker that dies, reports each task's error, and a
dashboard), so the same campaign runs on a laptop and on a cluster.

What crosses the wire: the task function (by reference: workers import
``spft_drake``), its argument (a scenario: plain dataclasses) and its result
(numbers and numpy arrays). Drake systems and Contexts do not pickle; each
worker builds its own diagrams. A task is a pure function of its argument,
so every engine gives the same results (``tests/test_campaign.py`` compares
them bit for bit).

Faults of the engine: a worker that dies mid-task has its task rerun on
another worker by the scheduler (up to ``ALLOWED_FAILURES`` times); a task
that raises is reported with its label and error in its outcome, and every
other task still runs.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import os
import sys
import time
import traceback
import uuid
from collections.abc import Callable, Sequence
from dataclasses import dataclass

#: Environment variable naming a scheduler (Dask's own name for it).
SCHEDULER_ENV = "DASK_SCHEDULER_ADDRESS"
#: Times the scheduler may lose a task's worker before it gives the task up.
ALLOWED_FAILURES = 3


@dataclass(frozen=True)
class TaskOutcome:
    """One task's result, or why there is none.

    Attributes:
        label: The task's name (e.g. ``machine seed 107``).
        result: What the task returned; None when it raised.
        error: The exception's type and message when it raised, else None.
        details: The remote traceback's last lines when it raised.
    """

    label: str
    result: object = None
    error: str | None = None
    details: str = ""

    @property
    def ok(self) -> bool:
        return self.error is None


@dataclass(frozen=True)
class CampaignRun:
    """The outcomes of a campaign, in argument order, and how it ran."""

    outcomes: list[TaskOutcome]
    engine: str
    workers: int
    wall_time: float
    dashboard: str = ""

    @property
    def failed(self) -> list[TaskOutcome]:
        return [o for o in self.outcomes if not o.ok]


def engine_of(serial: bool = False, scheduler: str | None = None) -> str:
    """The engine a command asked for: ``serial``, a scheduler address (option or environment), or ``local``."""
    if serial:
        return "serial"
    address = scheduler or os.environ.get(SCHEDULER_ENV, "")
    return address if address else "local"


def check_engine(engine: str, *, timeout: float = 5.0) -> None:
    """Raise SpftInputError now, before any work, when a scheduler address cannot be reached.

    A TCP connection to the address (``tcp://HOST:PORT``) within ``timeout``
    seconds; ``serial`` and ``local`` need nothing.
    """
    if engine in ("serial", "local"):
        return
    import socket
    from urllib.parse import urlsplit

    from spft_drake.errors import SpftInputError

    parts = urlsplit(engine if "://" in engine else f"tcp://{engine}")
    try:
        host, port = parts.hostname, parts.port
    except ValueError:
        host, port = None, None
    if parts.scheme != "tcp" or not host or not port:
        raise SpftInputError(f"{engine!r} is not a scheduler address: expected tcp://HOST:PORT", field="--scheduler")
    try:
        socket.create_connection((host, port), timeout=timeout).close()
    except OSError as e:
        raise SpftInputError(
            f"cannot reach the Dask scheduler at {engine}: {e.strerror or e}", field="--scheduler"
        ) from None


def run_campaign(
    task: Callable,
    arguments: Sequence,
    labels: Sequence[str],
    *,
    engine: str = "local",
    workers: int | None = None,
    say: Callable[[str], None] | None = None,
    progress_bar: bool = True,
) -> CampaignRun:
    """Run ``task(argument)`` for every argument; see the module docstring.

    Args:
        task: A module-level function (workers import it by name).
        arguments: One per task (picklable: scenarios, numbers).
        labels: One name per task, for progress and errors.
        engine: ``serial``, ``local`` or a scheduler address.
        workers: Local worker processes (default: one per core).
        say: Lines of progress (stderr in the commands).
        progress_bar: Draw Dask's progress bar on stderr.
    """
    say = say or (lambda _line: None)
    if len(labels) != len(arguments):
        raise ValueError("one label per argument")
    check_engine(engine)
    t0 = time.perf_counter()
    if engine == "serial":
        outcomes = []
        for k, (argument, label) in enumerate(zip(arguments, labels, strict=True)):
            outcomes.append(_call(task, argument, label))
            say(f"  {label}: {'done' if outcomes[-1].ok else 'FAILED'} ({k + 1}/{len(arguments)})")
        return CampaignRun(outcomes, "serial", 1, time.perf_counter() - t0)
    return _run_dask(task, arguments, labels, engine, workers, say, progress_bar, t0)


def _call(task, argument, label) -> TaskOutcome:
    try:
        return TaskOutcome(label, result=task(argument))
    except Exception as e:  # noqa: BLE001 (a task's failure is reported, the campaign goes on)
        return TaskOutcome(label, error=f"{type(e).__name__}: {e}", details=_tail(traceback.format_exc()))


def _tail(text: str, lines: int = 6) -> str:
    return "\n".join(text.strip().splitlines()[-lines:])


class _ProgressFeedCancelled(logging.Filter):
    """Drops the scheduler's log of the progress bar's feed cancelled at shutdown.

    The scheduler feeds the progress bar every ``interval`` until a write fails; a cluster closed
    within that interval after the bar has finished cancels the feed's sleep, which the scheduler
    logs as an error with its traceback, though nothing went wrong (distributed 2026.11).
    """

    def filter(self, record: logging.LogRecord) -> bool:
        exc = record.exc_info[1] if record.exc_info else None
        return not isinstance(exc, asyncio.CancelledError)


@contextlib.contextmanager
def _quiet_feed_cancellation():
    logger, quiet = logging.getLogger("distributed.scheduler"), _ProgressFeedCancelled()
    logger.addFilter(quiet)
    try:
        yield
    finally:
        logger.removeFilter(quiet)


def _run_dask(task, arguments, labels, engine, workers, say, progress_bar, t0) -> CampaignRun:
    import dask
    from distributed import Client, LocalCluster, wait

    with contextlib.ExitStack() as stack:
        stack.enter_context(_quiet_feed_cancellation())
        # The scheduler reruns a task whose worker died; give up after this many losses.
        stack.enter_context(dask.config.set({"distributed.scheduler.allowed-failures": ALLOWED_FAILURES}))
        if engine == "local":
            n = workers or os.cpu_count() or 1
            cluster = stack.enter_context(
                LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0", silence_logs=40)
            )
            client = stack.enter_context(Client(cluster))
            where = f"local cluster of {n} worker processes"
        else:
            try:
                client = stack.enter_context(Client(engine, timeout="20s"))
            except (OSError, TimeoutError) as e:
                from spft_drake.errors import SpftInputError

                raise SpftInputError(f"cannot reach the Dask scheduler: {e}", field="--scheduler") from None
            where = f"scheduler {engine}"
        n_workers = len(client.scheduler_info(n_workers=-1).get("workers", {}))
        dashboard = client.dashboard_link or ""
        say(f"  Dask: {where}, {n_workers} workers; dashboard {dashboard or '(none)'}")
        # Keys unique to this campaign: two campaigns may share a scheduler.
        token = uuid.uuid4().hex[:8]
        futures = [
            client.submit(task, argument, key=f"{label.replace(' ', '-')}-{k}-{token}", pure=False)
            for k, (argument, label) in enumerate(zip(arguments, labels, strict=True))
        ]
        if progress_bar:
            from distributed.diagnostics.progressbar import TextProgressBar

            # Redrawn every 0.1 s on a terminal, every 2 s into a file.
            interval = "100ms" if sys.stderr.isatty() else "2s"
            with contextlib.redirect_stdout(sys.stderr):
                TextProgressBar(futures, interval=interval)
                print(file=sys.stderr)
        wait(futures)
        outcomes = []
        for future, label in zip(futures, labels, strict=True):
            if future.status == "finished":
                outcomes.append(TaskOutcome(label, result=future.result()))
            else:
                error = future.exception()
                tb = future.traceback()
                details = _tail("".join(traceback.format_tb(tb))) if tb is not None else ""
                outcomes.append(TaskOutcome(label, error=f"{type(error).__name__}: {error}", details=details))
        return CampaignRun(outcomes, engine, n_workers, time.perf_counter() - t0, dashboard)
