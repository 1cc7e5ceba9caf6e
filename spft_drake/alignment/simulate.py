"""``simulate``: calibrate, then align, then write what happened (``spft simulate``, ``make demo``).

A docking scenario with a calibration run makes that run first, away from the
mating fixture (its tour would drive the pins into the bushings): the order of
a real cell too. Then ``simulation.run_simulation`` runs the alignment.
"""

import shutil
import tempfile
from pathlib import Path

from spft_drake.alignment.calibration_first import identified_first
from spft_drake.alignment.resolved_run import ResolvedRun, as_run, resolve_run
from spft_drake.alignment.scenario import AlignmentScenario
from spft_drake.alignment.simulation import SimulationResult, run_simulation


def simulate(
    run: ResolvedRun | AlignmentScenario,
    *,
    output_dir: Path | str | None = None,
    meshcat=None,
    record: bool = True,
    realtime_rate: float = 0.0,
    progress=print,
) -> SimulationResult:
    """Run calibration and alignment on the simulated station.

    Args:
        run: What to run (``load_run``; a scenario is resolved first).
        output_dir: Where to write outputs; None writes nothing.
        meshcat: A Meshcat to draw in live (``--meshcat``); with None and
            ``record`` and an ``output_dir``, a headless Meshcat records the
            replay.
        record: Save the Meshcat replay as ``replay.html``.
        realtime_rate: Pace the simulation to this multiple of the wall clock (0: as fast as it goes).
        progress: Called with one line of text now and then (None: silent).

    Returns:
        The summary, the logs and the files written.
    """
    run = as_run(run)
    identified_before, scratch = None, None
    try:
        if run.scenario.docking.enabled and run.scenario.calibration.run:
            say = progress or (lambda _line: None)
            say("spft simulate: docking; the calibration run first, away from the mating fixture")
            if output_dir is None:
                # The calibration file lives until the diagram has read it.
                scratch = Path(tempfile.mkdtemp(prefix="spft-docking-"))
            scenario, identified_before = identified_first(run.scenario, Path(output_dir or scratch), say)
            run = resolve_run(scenario)
        return run_simulation(
            run,
            output_dir=output_dir,
            meshcat=meshcat,
            record=record,
            realtime_rate=realtime_rate,
            progress=progress,
            identified_before=identified_before,
        )
    finally:
        if scratch is not None:
            shutil.rmtree(scratch, ignore_errors=True)
