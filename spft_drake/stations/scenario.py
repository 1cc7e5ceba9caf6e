"""The station scenario: what to build, loaded from YAML (the shipped ones in ``diagrams/``)."""

import dataclasses

from pydrake.multibody.plant import MultibodyPlantConfig

from spft_drake import DIAGRAMS_DIR
from spft_drake.schema import integer, number, vector
from spft_drake.stations.faults import FaultSpec
from spft_drake.stations.limb_sensors import LimbSensorConfig

#: The default scenario.
DEFAULT_SCENARIO = DIAGRAMS_DIR / "station.yaml"


def _default_plant_config() -> MultibodyPlantConfig:
    return MultibodyPlantConfig(time_step=1e-3, discrete_contact_approximation="sap", use_sampled_output_ports=False)


@dataclasses.dataclass
class AsBuiltConfig:
    """How the simulated machine differs from the nominal model (all zero: it does not).

    Attributes:
        joint_centre_std: Manufacturing error of every joint centre A_i, B_i,
            per axis (m); a seeded Gaussian draw moves the as-built joints.
        load_cell_offset_std: Seeded draw of each load cell's offset (N),
            added to ``sensors.load_cell_offset``.
        load_cell_gain_std: Seeded draw of each cell's relative gain error,
            added to ``sensors.load_cell_gain_error``.
        encoder_offset_std: Seeded draw of each encoder's zero offset (m),
            added to the platform file's ``encoder_offsets``: the encoder
            reads the joint-centre distance plus it, and the machine's servo,
            which closes on the encoder, holds the leg at the command minus it.
        leg_mass_std: Seeded relative spread of the legs' masses: the
            cylinders' and the rods' masses are the platform file's times
            (1 + draw), one draw each, the same for all six legs.
        platform: The drawing the machine was built to, when it is not the
            station's ``platform`` (looked up as ``platform`` is; empty: the
            same file). The draws apply to this file, while the
            estimator reads ``platform``: e.g. the drawing here and its
            kinematic calibration (``spft calibrate-kinematics``) there.
        seed: Seed of these draws (made once, when the station is built).
    """

    joint_centre_std: float = number(0.0, ge=0.0, le=0.01, unit="m")
    load_cell_offset_std: float = number(0.0, ge=0.0, le=1e4, unit="N")
    load_cell_gain_std: float = number(0.0, ge=0.0, le=0.5)
    encoder_offset_std: float = number(0.0, ge=0.0, le=0.002, unit="m")
    leg_mass_std: float = number(0.0, ge=0.0, le=0.3)
    platform: str = ""
    seed: int = integer(0, ge=0, le=2**32 - 1)


@dataclasses.dataclass
class VisualizationConfig:
    """Meshcat drawing (used only when the station is given a Meshcat).

    Attributes:
        publish_period: Seconds between drawn frames.
        newtons_per_meter: Length scale of wrench arrows: 200 N/m draws the
            intention's 60 N threshold 0.3 m long, plain beside a component
            of about a metre.
    """

    publish_period: float = number(1.0 / 32.0, gt=0.0, le=10.0, unit="s")
    newtons_per_meter: float = number(200.0, gt=0.0, le=1e7, unit="N/m")


@dataclasses.dataclass
class StationScenario:
    """Everything ``MakeStewartStation`` needs.

    Attributes:
        platform: Geometry file: absolute, or looked up beside the scenario
            file, then among the shipped ``models/`` (``spft_drake.datafiles``).
        fixtures: Weld the assembly fixtures (the platform file's ``fixtures``
            mass and barycentre) to the platform.
        payloads: Names of ``models/multibody.yaml`` payloads to weld to P.
        initial_pose_offset: Initial pose minus the home pose (m, rad).
        plant_config: Discrete SAP plant, 1 ms by default (docs/drake.md, section
            The plant), its output ports unsampled (docs/drake.md, section
            Unsampled output ports: the sensors read the same).
        sensors: Encoder and load-cell figures.
        as_built: Manufacturing errors of the simulated machine.
        visualization: Meshcat drawing.
        gravity: Gravitational acceleration, m/s^2, for both the simulated
            plant and the estimator's model; None (the default) takes the
            platform file's. The paper's known-load experiment uses 10.
        faults: Faults to rehearse: wrong readings or a shove, from a given
            time (``spft_drake.stations.faults``); none by default.
        mating: A mating fixture to mount (``models/mating_fixture.yaml``:
            pins on the component, bushings beside the platform, point
            contact), looked up as ``platform`` is; empty: none.
    """

    platform: str = "reference_platform.yaml"
    fixtures: bool = False
    payloads: list[str] = dataclasses.field(default_factory=list)
    initial_pose_offset: list[float] = vector([0.0] * 6, length=6, ge=-1.0, le=1.0, unit="m, rad")
    plant_config: MultibodyPlantConfig = dataclasses.field(default_factory=_default_plant_config)
    sensors: LimbSensorConfig = dataclasses.field(default_factory=LimbSensorConfig)
    as_built: AsBuiltConfig = dataclasses.field(default_factory=AsBuiltConfig)
    visualization: VisualizationConfig = dataclasses.field(default_factory=VisualizationConfig)
    gravity: float | None = number(None, gt=0.0, le=100.0, unit="m/s^2", optional=True)
    faults: list[FaultSpec] = dataclasses.field(default_factory=list)
    mating: str = ""
