"""The cooperative station's scenario: two or more platforms, each placed in the world, carrying one component.

``diagrams/cooperative.yaml`` is the shipped one; ``load_cooperative_scenario``
reads and checks it. Each platform is a whole station scenario (its platform
file, fixtures, sensors and their seeds, as-built draws, faults) placed by
its base pose; the plant's configuration and gravity are the cooperative
scenario's, for all of them.
"""

import dataclasses
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlantConfig

from spft_drake import DIAGRAMS_DIR, MODELS_DIR
from spft_drake.core.cooperative import CooperativeLayout, attachment_frames
from spft_drake.datafiles import find_data_file
from spft_drake.errors import SpftInputError
from spft_drake.multibody.component import ComponentData, load_component
from spft_drake.multibody.plant import platform_transform
from spft_drake.schema import load_checked_file, number, vector
from spft_drake.stations.machine import Machine, localize_station, validate
from spft_drake.stations.scenario import StationScenario, VisualizationConfig, _default_plant_config

#: The shipped cooperative scenario: a 3 m component on two reference platforms 2.5 m apart.
COOPERATIVE_SCENARIO = DIAGRAMS_DIR / "cooperative.yaml"


@dataclasses.dataclass
class PlacedPlatform:
    """One platform of a cooperative station.

    Attributes:
        name: Its name: the prefix of its ports (``left.limb_forces_measured``) and systems. A lower-case word.
        station: The platform as a station scenario (its ``plant_config`` and ``gravity`` are not used).
        base_pose: Where its base frame B stands in the world W, nominal: [x, y, z, alpha, 0, 0] (m, rad; the
            base level, turned by alpha about the vertical).
        base_pose_error: Where the base actually stands, as a pose in the nominal B (m, rad).
        fixture_error: How the fixture that holds the component on this platform is mounted off its nominal
            frame, as a pose in that frame (m, rad).
    """

    name: str = "left"
    station: StationScenario = dataclasses.field(default_factory=StationScenario)
    base_pose: list[float] = vector([0.0] * 6, length=6, ge=-100.0, le=100.0, unit="m, rad")
    base_pose_error: list[float] = vector([0.0] * 6, length=6, ge=-0.1, le=0.1, unit="m, rad")
    fixture_error: list[float] = vector([0.0] * 6, length=6, ge=-0.1, le=0.1, unit="m, rad")


@dataclasses.dataclass
class CooperativeScenario:
    """Everything ``MakeCooperativeStation`` needs.

    Attributes:
        platforms: The platforms, in the order of the component's attachments.
        component: The component file (``spft_drake.multibody.component``), looked up beside the scenario,
            then among the shipped ``models/``.
        component_pose: Where the component's frame C sits in W with every platform at its home pose,
            nominal (m, rad).
        settle_time: How long the plant holds the start before t = 0, so that the legs have taken up the
            component's weight when the run starts (s; 0: start unloaded).
        plant_config: The plant, for all platforms.
        gravity: m/s^2 for the plant and every platform's model; None: the first platform file's.
        visualization: Meshcat drawing.
    """

    platforms: list[PlacedPlatform] = dataclasses.field(default_factory=list)
    component: str = "long_component.yaml"
    component_pose: list[float] = vector([0.0] * 6, length=6, ge=-100.0, le=100.0, unit="m, rad")
    settle_time: float = number(0.3, ge=0.0, le=10.0, unit="s")
    plant_config: MultibodyPlantConfig = dataclasses.field(default_factory=_default_plant_config)
    gravity: float | None = number(None, gt=0.0, le=100.0, unit="m/s^2", optional=True)
    visualization: VisualizationConfig = dataclasses.field(default_factory=VisualizationConfig)


@dataclasses.dataclass(frozen=True)
class ResolvedCooperative:
    """A checked cooperative scenario: its machines, component and placements (``load_cooperative_scenario``).

    Attributes:
        scenario: The scenario, file names resolved.
        machines: Each platform's machine (``stations.machine.Machine``), in order.
        component: The component.
        X_WB_nominal, X_WB: Each base's nominal and actual pose in W.
        X_WC: The component's nominal pose in W.
    """

    scenario: CooperativeScenario
    machines: tuple[Machine, ...]
    component: ComponentData
    X_WB_nominal: tuple[RigidTransform, ...]
    X_WB: tuple[RigidTransform, ...]
    X_WC: RigidTransform

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.scenario.platforms)


def load_cooperative_scenario(
    filename: Path | str = COOPERATIVE_SCENARIO, *, overrides: str | None = None
) -> ResolvedCooperative:
    """Load, check and resolve the ``cell`` of a cooperative scenario file; SpftInputError names the file, the field
    (within ``cell``) and the range."""
    scenario, where = load_checked_file(
        CooperativeScenario, filename, "cooperative scenario", overrides=overrides, child="cell"
    )
    return resolve_cooperative(scenario, folders=[Path(filename).resolve().parent], path=where)


def resolve_cooperative(
    scenario: CooperativeScenario, *, folders=(), path=None, prefix: str = ""
) -> ResolvedCooperative:
    """Check what ties the fields together (names, levels, the component's attachments) and resolve the files.

    ``prefix`` goes before the fields errors name (``cell.`` in a run scenario).
    """
    if len(scenario.platforms) < 2:
        raise SpftInputError(
            f"a cooperative station needs two or more platforms, got {len(scenario.platforms)}",
            path=path,
            field=f"{prefix}platforms",
        )
    names = [p.name for p in scenario.platforms]
    for i, name in enumerate(names):
        if not (name.isidentifier() and name.islower()) or names.index(name) != i:
            raise SpftInputError(
                f"a platform's name is a distinct lower-case word (a port prefix), got {name!r}",
                path=path,
                field=f"{prefix}platforms[{i}].name",
            )
    component_path = find_data_file(
        scenario.component, folders, MODELS_DIR, what="component", path=path, field=f"{prefix}component"
    )
    scenario = dataclasses.replace(scenario, component=str(component_path))
    component = load_component(component_path)
    if len(component.attachments) != len(scenario.platforms):
        raise SpftInputError(
            f"{component_path} has {len(component.attachments)} attachments for {len(scenario.platforms)} platforms",
            path=path,
            field=f"{prefix}platforms",
        )
    machines, placed = [], []
    for i, platform in enumerate(scenario.platforms):
        if platform.base_pose[4] != 0.0 or platform.base_pose[5] != 0.0:
            raise SpftInputError(
                "a base stands level: base_pose is [x, y, z, alpha, 0, 0] (its errors go in base_pose_error)",
                path=path,
                field=f"{prefix}platforms[{i}].base_pose",
            )
        field = f"{prefix}platforms[{i}].station."
        station = dataclasses.replace(
            localize_station(platform.station, folders, path=path, prefix=field),
            plant_config=scenario.plant_config,
            gravity=scenario.gravity,
        )
        shoves = [j for j, f in enumerate(station.faults) if f.kind == "shove"]
        if shoves:
            raise SpftInputError(
                "a shove pushes one platform; in a cooperative cell the hand's external_wrench pushes the component",
                path=path,
                field=f"{field}faults[{shoves[0]}].kind",
            )
        machine = validate(station, path=path, prefix=field)
        if machines and machine.as_built.gravity != machines[0].as_built.gravity:
            raise SpftInputError(
                f"the platform files give g = {machines[0].as_built.gravity:g} and {machine.as_built.gravity:g}"
                " m/s^2: set the scenario's gravity",
                path=path,
                field=f"{prefix}gravity",
            )
        placed.append(dataclasses.replace(platform, station=station))
        machines.append(machine)
    scenario = dataclasses.replace(scenario, platforms=placed)
    return _resolved(scenario, machines, component)


def _resolved(scenario: CooperativeScenario, machines: list[Machine], component: ComponentData) -> ResolvedCooperative:
    nominal = tuple(platform_transform(p.base_pose) for p in scenario.platforms)
    actual = tuple(X @ platform_transform(p.base_pose_error) for X, p in zip(nominal, scenario.platforms, strict=True))
    X_WC = platform_transform(np.asarray(scenario.component_pose))
    return ResolvedCooperative(scenario, tuple(machines), component, nominal, actual, X_WC)


def cooperative_layout(run: ResolvedCooperative, *, actual: bool = False) -> CooperativeLayout:
    """What the estimator is told of the cell: the nominal bases, fixtures and component (``actual``: the plant's
    bases and fixtures, for tests and evaluation only)."""
    X_WB = [X.GetAsMatrix4() for X in (run.X_WB if actual else run.X_WB_nominal)]
    errors = [p.fixture_error if actual and any(p.fixture_error) else None for p in run.scenario.platforms]
    X_PF = attachment_frames(
        [X.GetAsMatrix4() for X in run.X_WB_nominal],
        [m.nominal.home_pose for m in run.machines],
        run.X_WC.GetAsMatrix4(),
        run.component.attachments,
        errors,
    )
    return CooperativeLayout(
        X_WB=np.array(X_WB),
        X_PF=X_PF,
        attachments=np.asarray(run.component.attachments, dtype=float),
        weight=run.component.mass * run.machines[0].as_built.gravity,
        barycenter=np.asarray(run.component.barycenter, dtype=float),
    )
