"""Stations: the plant side of a diagram (DESIGN.md 3), simulated or hardware.

``MakeStewartStation(scenario, *, meshcat=None)`` builds the simulated one from
a ``StationScenario`` (``load_scenario("diagrams/station.yaml")``);
``MakeStewartStation(scenario, hardware=True, driver=...)`` the hardware
station over LCM (``spft_drake.hardware``), with the same contract ports.
"""

from spft_drake.stations.scenario import DEFAULT_SCENARIO, AsBuiltConfig, StationScenario, load_scenario
from spft_drake.stations.stewart_station import (
    SIMULATION_ONLY_INPUT_PORTS,
    SIMULATION_ONLY_OUTPUT_PORTS,
    STATION_INPUT_PORTS,
    STATION_OUTPUT_PORTS,
    MakeStewartStation,
    is_simulation_only,
)

__all__ = [
    "DEFAULT_SCENARIO",
    "SIMULATION_ONLY_INPUT_PORTS",
    "SIMULATION_ONLY_OUTPUT_PORTS",
    "STATION_INPUT_PORTS",
    "STATION_OUTPUT_PORTS",
    "AsBuiltConfig",
    "MakeStewartStation",
    "StationScenario",
    "is_simulation_only",
    "load_scenario",
]
