"""Calibrating first: a scenario turned into one that loads a gravity calibration instead of running one.

A fault matrix, a campaign or a docking run identifies the gravity model
once and starts every run from it:

- ``identified_first``: the scenario's calibration run, simulated now (a
  docking scenario's away from the mating fixture), saved to a file;
- ``calibrated``: the same, the scenario alone;
- ``design_calibrated``: no simulation (``--quick``): the model a noiseless
  calibration run of the nominal machine would identify, from the design data.
"""

import dataclasses
from pathlib import Path

import numpy as np

from spft_drake.alignment.resolved_run import resolve_run
from spft_drake.alignment.scenario import AlignmentScenario
from spft_drake.alignment.simulation import run_simulation
from spft_drake.core.gravity import GravityModel, identify_gravity, save_calibration
from spft_drake.multibody.leg_statics import leg_weight_wrench


def calibrated(scenario: AlignmentScenario, folder: Path, say=None) -> AlignmentScenario:
    """The scenario with ``calibration: {run: false, file: ...}``: its own file, or one identified now."""
    return identified_first(scenario, folder, say)[0]


def identified_first(scenario: AlignmentScenario, folder: Path, say=None):
    """As ``calibrated``, with the identification the calibration run made (None when none ran).

    A docking scenario's calibration run is made away from the mating fixture (the station without
    it, the operator absent): its tour would drive the pins into the bushings. That is the order on
    a real cell too: calibrate the loaded platform, then bring it to the fixture.

    Returns:
        (the scenario, the identification or None).
    """
    if not scenario.calibration.run:
        return scenario, None
    if say:
        where = " away from the mating fixture" if scenario.docking.enabled else ""
        say(f"identifying the gravity model once (the scenario's calibration run{where})")
    station = without_faults(scenario.station)
    short = dataclasses.replace(scenario, max_alignment_time=0.1, hold_after_aligned=0.0, station=station)
    if scenario.docking.enabled:
        short = dataclasses.replace(
            short,
            station=dataclasses.replace(station, mating=""),
            docking=dataclasses.replace(scenario.docking, enabled=False),
        )
    result = run_simulation(short, output_dir=None, record=False, progress=None)
    if result.identification is None:
        raise RuntimeError(f"the calibration run failed: {result.summary.get('reason')}")
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "calibration.yaml"
    save_calibration(path, result.identification)
    loaded = dataclasses.replace(scenario.calibration, run=False, file=str(path))
    return dataclasses.replace(scenario, calibration=loaded), result.identification


def design_calibrated(scenario: AlignmentScenario, folder: Path) -> AlignmentScenario:
    """The scenario with a calibration file from the design data (``--quick``): no calibration run.

    The scenario's gravity model (paper or extended) fitted to the design's weight and
    barycentre plus the legs' own weight at the scenario's calibration poses: what a
    calibration run of the nominal machine would identify without noise.
    """
    run = resolve_run(scenario)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "calibration.yaml"
    model = run.nominal_gravity_model
    identification = design_identification(
        run.geometry, model.weight, model.barycenter, run.calibration_poses, scenario.calibration.gravity_model
    )
    save_calibration(path, identification)
    return dataclasses.replace(
        scenario, calibration=dataclasses.replace(scenario.calibration, run=False, file=str(path))
    )


def design_identification(geometry, weight: float, barycenter, poses, model: str):
    """The ``model`` gravity model ("paper" or "extended") a noiseless calibration at ``poses`` identifies on a
    platform of this weight (N) and barycentre (in P) whose legs weigh what ``geometry`` says."""
    wrenches = GravityModel(weight, np.asarray(barycenter, dtype=float)).wrench(poses) + leg_weight_wrench(
        geometry, poses
    )
    return identify_gravity(poses, wrenches, model=model, geometry=geometry)


def without_faults(station):
    """The station scenario with no faults (a calibration run, or a baseline, runs on the healthy machine)."""
    return dataclasses.replace(station, faults=[])
