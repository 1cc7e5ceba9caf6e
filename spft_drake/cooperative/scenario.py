"""The cooperative alignment scenario: the cell, the estimator and controller chain, the operator, the target."""

import copy
import dataclasses
import functools
import math
from pathlib import Path

import numpy as np

from spft_drake.alignment.resolved_run import check_chain_links
from spft_drake.alignment.scenario import EstimatorConfig, OperatorScenario
from spft_drake.core.cooperative import (
    CooperativeLayout,
    composite_inertia,
    leader_workspace,
    platform_setpoints,
    pose_matrix,
)
from spft_drake.core.fault_monitor import FaultMonitorConfig
from spft_drake.core.geometry import PlatformGeometry, Workspace
from spft_drake.core.gravity import MODEL_KINDS
from spft_drake.core.platform_modes import spatial_inertia
from spft_drake.core.servo_response import CarryingPlatform, ServoResponse, servo_response
from spft_drake.errors import SpftInputError
from spft_drake.hardware.config import StewartDriverConfig
from spft_drake.hardware.cooperative_station import check_drivers
from spft_drake.multibody import sdf_model
from spft_drake.schema import choice, load_checked_file, load_typed_file, number, vector
from spft_drake.stations.cooperative_scenario import (
    COOPERATIVE_SCENARIO,
    CooperativeScenario,
    ResolvedCooperative,
    cooperative_layout,
    resolve_cooperative,
)
from spft_drake.systems.alignment_controller import AlignmentControllerConfig
from spft_drake.systems.cooperative_commander import InternalWrenchLoopConfig

#: The machines' links ``spft cooperative --hardware`` lays over the scenario.
DEFAULT_DRIVER_FILE = COOPERATIVE_SCENARIO.parent / "cooperative_hardware.yaml"


@functools.cache
def _shipped_chain() -> dict:
    """The estimator, motion-law, internal-wrench and fault-monitor sections of ``diagrams/cooperative.yaml``,
    each over its dataclass's defaults: the defaults of a cooperative run, so that a scenario that gives its
    own cell and leaves the chain out gets the chain tuned for a heavy component on several platforms (the
    servo-model compensation above all: a single platform's set-point compensation makes such a component
    buzz on its legs), from the one file that states it."""
    sections = {
        "estimator": EstimatorConfig,
        "controller": AlignmentControllerConfig,
        "internal_wrench": InternalWrenchLoopConfig,
        "fault_monitor": FaultMonitorConfig,
    }
    return {
        name: load_typed_file(schema, COOPERATIVE_SCENARIO, schema(), "cooperative scenario", child=name)
        for name, schema in sections.items()
    }


def _shipped(name: str):
    return lambda: copy.deepcopy(_shipped_chain()[name])


def _operator() -> OperatorScenario:
    return OperatorScenario(handle_point=[1.2, 0.0, 0.4])


@dataclasses.dataclass
class CooperativeRunScenario:
    """Everything a cooperative alignment run needs (``diagrams/cooperative.yaml``).

    Attributes:
        cell: The platforms and the component (``stations.cooperative_scenario``).
        estimator: Each platform's FK and gravity compensation, and the intention (as an alignment run's).
            This section's, ``controller``'s, ``internal_wrench``'s and ``fault_monitor``'s defaults are
            ``diagrams/cooperative.yaml``'s: a scenario that leaves them out gets the shipped cell's chain.
        gravity_model: Each platform's own gravity model, fitted to its design (platform and fixtures,
            legs included for "extended") without the component: what calibrating it before the component
            was mounted gives, noise-free.
        controller: The component's motion law (the first platform's alignment controller).
        internal_wrench: The internal-wrench loop.
        fault_monitor: Each platform's fault monitor (its limb checks; the push checked on the first
            platform's, where the push is reported): a fault on any stops them all, under control.
        operator: The simulated operator; ``handle_point`` is in C.
        operator_point: Where the push is judged, in C (m); empty: the handle point.
        pivot: The point the component turns about and whose speed the law sets, in C (m); empty: the
            component's reference point.
        start_pose_offset, target_pose_offset: The component's start and target: its nominal pose plus
            these (m, rad, in W).
        max_alignment_time, hold_after_aligned: When a run gives up, and how long it holds once aligned (s).
        position_tolerance, orientation_tolerance: Aligned when the reference point is this near its target
            and the component's angles as near.
        log_period: Logging period, s.
        hardware: Build the cell's machines (one ``MakeHardwareStation`` each, on ``drivers``) instead of the
            simulated cell: no simulated hand, nothing that reads the plant's truth.
        drivers: With ``hardware``, each platform's link (LCM URL, channels, watchdog), in the cell's order;
            no two machines on one channel.
    """

    cell: CooperativeScenario = dataclasses.field(default_factory=CooperativeScenario)
    estimator: EstimatorConfig = dataclasses.field(default_factory=_shipped("estimator"))
    gravity_model: str = choice("extended", MODEL_KINDS)
    controller: AlignmentControllerConfig = dataclasses.field(default_factory=_shipped("controller"))
    internal_wrench: InternalWrenchLoopConfig = dataclasses.field(default_factory=_shipped("internal_wrench"))
    fault_monitor: FaultMonitorConfig = dataclasses.field(default_factory=_shipped("fault_monitor"))
    operator: OperatorScenario = dataclasses.field(default_factory=_operator)
    operator_point: list[float] = vector([], length=(0, 3), ge=-50.0, le=50.0, unit="m")
    pivot: list[float] = vector([], length=(0, 3), ge=-50.0, le=50.0, unit="m")
    start_pose_offset: list[float] = vector([0.0] * 6, length=6, ge=-1.0, le=1.0, unit="m, rad")
    target_pose_offset: list[float] = vector([0.0] * 6, length=6, ge=-1.0, le=1.0, unit="m, rad")
    max_alignment_time: float = number(60.0, gt=0.0, le=1e5, unit="s")
    hold_after_aligned: float = number(1.0, ge=0.0, le=1e4, unit="s")
    position_tolerance: float = number(0.1e-3, gt=0.0, le=0.1, unit="m")
    orientation_tolerance: float = number(math.radians(0.01), gt=0.0, le=0.5, unit="rad")
    log_period: float = number(0.005, gt=0.0, le=10.0, unit="s")
    hardware: bool = False
    drivers: list[StewartDriverConfig] = dataclasses.field(default_factory=list)


@dataclasses.dataclass(frozen=True)
class ResolvedCooperativeRun:
    """A cooperative run checked and resolved once (``load_cooperative_run``).

    Attributes:
        scenario: The scenario.
        cell: The cell, each platform starting where the component's start puts it.
        layout: What the estimator and controller are told of the cell (nominal).
        geometries: Each platform's nominal geometry.
        leader_geometry: The first platform's, its workspace box shrunk so that every platform stays in its own
            (``core.cooperative.leader_workspace``).
        start_setpoints: (N, 6) each platform's start.
        start_pose, target_pose: The component's (C in W, [x, y, z, alpha, beta, gamma]).
        operator_point, pivot: In C (m).
        X_P0C: C in the first platform's P (4 x 4, nominal): how its points are told to its controller.
    """

    scenario: CooperativeRunScenario
    cell: ResolvedCooperative
    layout: CooperativeLayout
    geometries: tuple[PlatformGeometry, ...]
    leader_geometry: PlatformGeometry
    start_setpoints: np.ndarray
    start_pose: np.ndarray
    target_pose: np.ndarray
    operator_point: np.ndarray
    pivot: np.ndarray
    X_P0C: np.ndarray

    @property
    def names(self) -> tuple[str, ...]:
        return self.cell.names

    def assembly_in_leader(self) -> tuple[float, np.ndarray, np.ndarray]:
        """(mass, barycentre, rotational inertia about it) of what moves with the component, in the first
        platform's P (nominal): the component and every platform's rigid system (platform, fixtures,
        payloads), each fixed to the component as the layout holds it. The legs are left out."""
        parts = [self._component_part()]
        for machine, X_P0P in zip(self.cell.machines, self.platforms_in_leader(), strict=True):
            parts.append((machine.mass, machine.barycenter, machine.rotational_inertia, X_P0P))
        return composite_inertia(parts)

    def _component_part(self) -> tuple:
        """The component as ``composite_inertia`` takes a part: mass, barycentre and inertia in C, and C in P_0."""
        component = self.cell.component
        inertia = np.diag(sdf_model.box_inertia(component.mass, component.size))
        return component.mass, component.barycenter, inertia, self.X_P0C

    def platforms_in_leader(self) -> list[np.ndarray]:
        """Each platform's P in the first platform's P (4 x 4, nominal: fixed to each other by the component)."""
        component = self.cell.component
        frames = []
        for k in range(len(self.cell.machines)):
            c = np.eye(4)
            c[:3, 3] = component.attachments[k]
            frames.append(self.X_P0C @ np.linalg.inv(self.layout.X_PF[k] @ np.linalg.inv(c)))
        return frames

    def servo_response(self) -> ServoResponse:
        """The component on every platform's legs, at the start, in the first platform's P (nominal):
        ``core.servo_response``, what ``estimator.dynamic_compensation.servo_model`` takes the motion from."""
        load = spatial_inertia(*composite_inertia([self._component_part()]))
        platforms = [
            CarryingPlatform(
                geometry,
                start,
                X_P0P,
                machine.mass,
                machine.barycenter,
                machine.rotational_inertia,
                machine.multibody.leg.kp,
                machine.multibody.leg.kd,
                machine.leg_own_inertia,
            )
            for geometry, start, X_P0P, machine in zip(
                self.geometries, self.start_setpoints, self.platforms_in_leader(), self.cell.machines, strict=True
            )
        ]
        return servo_response(platforms, load)

    def in_leader(self, point_C) -> np.ndarray:
        """A point of C in the first platform's P (nominal), m."""
        return self.X_P0C[:3, :3] @ np.asarray(point_C, dtype=float) + self.X_P0C[:3, 3]


def load_cooperative_run(
    filename: Path | str = COOPERATIVE_SCENARIO, *, overrides: str | None = None, driver_file: Path | str | None = None
):
    """Load, check and resolve a cooperative run scenario; SpftInputError names the file, the field and the range.

    ``driver_file`` is a partial scenario laid over the file before ``overrides`` (e.g.
    ``DEFAULT_DRIVER_FILE``: ``hardware: true`` and one ``drivers`` entry per platform).
    """
    layers = () if driver_file is None else (driver_file,)
    scenario, where = load_checked_file(
        CooperativeRunScenario, filename, "cooperative scenario", overrides=overrides, layers=layers
    )
    return resolve_cooperative_run(scenario, folders=[Path(filename).resolve().parent], path=where)


def resolve_cooperative_run(scenario: CooperativeRunScenario, *, folders=(), path=None) -> ResolvedCooperativeRun:
    """Resolve the cell, then the start (every platform where the component's start puts it) and the target."""
    cell = resolve_cooperative(scenario.cell, folders=folders, path=path, prefix="cell.")
    if scenario.hardware:
        check_drivers(list(cell.names), scenario.drivers, path=path)
    periods = [1.0 / m.sensors.sample_rate for m in cell.machines]
    check_chain_links(scenario.controller, scenario.estimator, scenario.operator.behaviour, path, periods)
    layout = cooperative_layout(cell)
    geometries = tuple(m.nominal for m in cell.machines)
    nominal = np.asarray(scenario.cell.component_pose, dtype=float)
    start = nominal + np.asarray(scenario.start_pose_offset, dtype=float)
    target = nominal + np.asarray(scenario.target_pose_offset, dtype=float)
    half = leader_workspace(layout, [g.home_pose for g in geometries], [g.workspace.half_widths for g in geometries])
    leader = dataclasses.replace(geometries[0], workspace=Workspace(translation=half[:3], rotation=half[3:]))
    setpoints = platform_setpoints(layout, pose_matrix(start))
    for field, pose in (("start_pose_offset", start), ("target_pose_offset", target)):
        q0 = platform_setpoints(layout, pose_matrix(pose))[0]
        if not leader.in_workspace(q0):
            raise SpftInputError(
                f"puts the component where some platform leaves its workspace: the first platform's set-point must"
                f" stay within {np.round(half[:3] * 1e3, 1).tolist()} mm and"
                f" {np.round(np.degrees(half[3:]), 2).tolist()} deg of its home",
                path=path,
                field=field,
            )
    platforms = [
        dataclasses.replace(
            placed,
            station=dataclasses.replace(placed.station, initial_pose_offset=(q - g.home_pose).tolist()),
        )
        for placed, q, g in zip(cell.scenario.platforms, setpoints, geometries, strict=True)
    ]
    cell = resolve_cooperative(
        dataclasses.replace(cell.scenario, platforms=platforms), folders=folders, path=path, prefix="cell."
    )
    component = cell.component
    handle = np.asarray(scenario.operator.handle_point, dtype=float)
    operator_point = np.asarray(scenario.operator_point or handle, dtype=float)
    pivot = np.asarray(scenario.pivot or component.reference_point, dtype=float)
    c0 = np.eye(4)
    c0[:3, 3] = component.attachments[0]
    X_P0C = layout.X_PF[0] @ np.linalg.inv(c0)
    run = ResolvedCooperativeRun(
        scenario, cell, layout, geometries, leader, setpoints, start, target, operator_point, pivot, X_P0C
    )
    return dataclasses.replace(run, scenario=dataclasses.replace(scenario, controller=_angular_limits_for_reach(run)))


def _angular_limits_for_reach(run: ResolvedCooperativeRun) -> AlignmentControllerConfig:
    """The motion law's angular speed and acceleration limits, each at most its translational limit over the
    farthest platform's distance (its o1) from the pivot: turning the component then moves no platform faster
    than the law moves the pivot."""
    pivot = run.in_leader(run.pivot)
    reach = max(float(np.linalg.norm(X_P0P[:3, 3] - pivot)) for X_P0P in run.platforms_in_leader())
    controller = run.scenario.controller
    a = controller.admittance
    if reach <= 0.0:
        return controller
    capped = dataclasses.replace(
        a,
        max_angular_speed=min(a.max_angular_speed, a.max_speed / reach),
        max_angular_acceleration=min(a.max_angular_acceleration, a.max_acceleration / reach),
    )
    return dataclasses.replace(controller, admittance=capped)


def monitor_limits(run: ResolvedCooperativeRun, k: int, check_period: float):
    """Platform k's fault monitor's numbers: its machine, the motion law's caps at the pivot, as far from its o1
    as the pivot is (the first platform's torque limit at the operator point); on machines the legs' readings
    lag their commands by the link too."""
    from spft_drake.core.fault_monitor import monitor_limits as limits

    scenario, machine = run.scenario, run.cell.machines[k]
    sensors = machine.sensors
    X_WP = run.layout.X_WB[k] @ pose_matrix(run.start_setpoints[k])
    X_WC = run.layout.component_pose(pose_matrix(run.start_setpoints[0]))
    pivot_W = X_WC[:3, :3] @ run.pivot + X_WC[:3, 3]
    reach = float(np.linalg.norm(pivot_W - X_WP[:3, 3]))
    admittance = scenario.controller.admittance
    intention = scenario.estimator.intention
    return limits(
        scenario.fault_monitor,
        machine.nominal,
        sample_period=1.0 / sensors.sample_rate,
        check_period=check_period,
        resolution=sensors.encoder_resolution,
        encoder_noise=sensors.encoder_noise_std,
        speeds=[(admittance.max_speed, admittance.max_angular_speed, reach)],
        force_threshold=intention.force_threshold,
        torque_threshold=intention.torque_threshold,
        leg_stiffness=machine.multibody.leg.kp or None,
        leg_damping=machine.multibody.leg.kd,
        hardware=scenario.hardware,
        load_cell_noise=sensors.load_cell_noise_std,
        torque_point=run.in_leader(run.operator_point) if k == 0 else (0.0, 0.0, 0.0),
    )
