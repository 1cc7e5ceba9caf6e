"""Stations: the plant side of a diagram (docs/architecture.md), simulated or hardware.

``MakeStewartStation(scenario, *, meshcat=None)`` builds the simulated one from
a ``StationScenario`` (``load_scenario("diagrams/station.yaml")``);
``spft_drake.hardware.MakeHardwareStation(scenario, driver)`` the hardware
station over LCM. Both offer the port contract of ``stations.contract``.
"""

from spft_drake.stations.contract import (
    SIMULATION_ONLY_INPUT_PORTS,
    SIMULATION_ONLY_OUTPUT_PORTS,
    STATION_INPUT_PORTS,
    STATION_OUTPUT_PORTS,
    is_simulation_only,
)
from spft_drake.stations.machine import load_scenario
from spft_drake.stations.scenario import DEFAULT_SCENARIO, AsBuiltConfig, StationScenario
from spft_drake.stations.stewart_station import MakeStewartStation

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
