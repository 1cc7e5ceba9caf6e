"""``spft experiment bandwidth``: the frequency response of the estimated wrench.

On the simulated station (the alignment scenario ``scenario``, its gravity
model the design data's: no calibration run), a sinusoidal wrench
``A sin(2 pi f t)`` at the operator point, along one axis of P at a time
(``fx`` ... ``mz``: the force, or the couple, at that point), one run per
axis and frequency of a logarithmic sweep. Two cases:

- ``held``: the sine alone, small enough that the intention stays idle: the
  platform is held by its legs' servos;
- ``moving``: a steady push above the force threshold along ``moving.direction``
  plus the (smaller) sine: the closed loop runs, the platform moves at a steady
  speed (admittance gain times the push's excess), and the sine modulates the
  commanded motion through the intention and the admittance.

Per run: the correlation window holds whole periods (at least ``sweep.periods``,
and at least ``sweep.min_window`` seconds) after ``settle`` seconds; the sine's
phasor (``core.frequency_response.sine_phasor``) of the true wrench
(``external_wrench_true``), of the estimate with the inertial compensation
(``dynamic_compensation``'s output) and of the gravity-compensated estimate
without it, from the same run, all judged at the operator point. Their ratio
on the driven axis is the gain and phase; the residual gives their spread
from the load cells' noise (seeded: run k uses seed ``seed + k``).

The model beside it (``core.platform_modes``): the moving rigid system and
the legs on six axial servo springs (the multibody data's ``kp``, ``kd``), its
natural frequencies and the response it predicts, in continuous time and as
the plant steps it. The estimator here runs at the sensors' rate (forward
kinematics every sample, as on the machine; the demo scenario's 5 ms is a
simulation economy) and every sample is logged. The runs are Dask tasks
(``campaign.run_campaign``: ``--serial``, ``--scheduler``, ``--workers``).
"""

import dataclasses
import functools
import math
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from spft_drake import DIAGRAMS_DIR
from spft_drake.core.frequency_response import phasor_noise, sine_phasor, sweep_frequencies, window_periods
from spft_drake.core.wrench import wrench_about_point
from spft_drake.errors import SpftInputError
from spft_drake.schema import choice, integer, number, raise_first_problem, vector

EXPERIMENT = "bandwidth"
#: The six axes at the operator point, in P, in wrench order.
AXES = ("fx", "fy", "fz", "mx", "my", "mz")
CASES = ("held", "moving")
#: A sine's amplitude at most this fraction of the intention's threshold (the filtered noise stays below the rest).
IDLE_FRACTION = 0.6


@dataclass
class SweepSettings:
    """The frequencies and the windows.

    Attributes:
        min_frequency: The sweep's lowest frequency, Hz.
        max_frequency: Its highest, Hz (below the sensors' Nyquist frequency).
        points_per_decade: Logarithmic spacing.
        periods: Whole periods correlated, at least.
        min_window: The window is at least this long (more whole periods at high frequency), s.
        settle: Seconds simulated before the window (the transients of the start).
        frequencies: Explicit frequencies (Hz) instead of the logarithmic sweep (empty: the sweep).
    """

    min_frequency: float = number(0.2, gt=0.0, le=1e4, unit="Hz")
    max_frequency: float = number(200.0, gt=0.0, le=1e4, unit="Hz")
    points_per_decade: int = integer(5, ge=1, le=100)
    periods: int = integer(2, ge=1, le=10000)
    min_window: float = number(1.5, ge=0.0, le=3600.0, unit="s")
    settle: float = number(0.3, ge=0.0, le=3600.0, unit="s")
    frequencies: list[float] = vector([], gt=0.0, le=1e4, unit="Hz")


@dataclass
class HeldCase:
    """The held case's amplitudes (the intention must stay idle: well below its thresholds).

    Attributes:
        force: Amplitude of a force axis, N.
        torque: Amplitude of a couple axis, N·m.
    """

    force: float = number(30.0, gt=0.0, le=1e5, unit="N")
    torque: float = number(10.0, gt=0.0, le=1e5, unit="N·m")


@dataclass
class MovingCase:
    """The moving case: a steady push plus a smaller sine.

    Attributes:
        enabled: Run it.
        push: The steady force at the operator point, N (above the intention's force threshold).
        direction: Its direction in P (normalised).
        force: The sine's amplitude on a force axis, N (the push less it must stay above the threshold).
        torque: On a couple axis, N·m.
        settle: Seconds before the window (the intention's filter and the start of the motion), s.
        start_offset: Where the run starts, added to the scenario's start pose (m, rad): the
            platform travels ``speed x duration`` along the push.
    """

    enabled: bool = True
    push: float = number(75.0, gt=0.0, le=1e5, unit="N")
    direction: list[float] = vector([1.0, 0.0, 0.0], length=3, ge=-1.0, le=1.0)
    force: float = number(10.0, gt=0.0, le=1e5, unit="N")
    torque: float = number(4.0, gt=0.0, le=1e5, unit="N·m")
    settle: float = number(1.0, ge=0.0, le=3600.0, unit="s")
    start_offset: list[float] = vector([-0.025, 0.0, 0.0, 0.0, 0.0, 0.0], length=6, ge=-1.0, le=1.0, unit="m, rad")


@dataclass
class BandwidthScenario:
    """``spft experiment bandwidth``: see the module docstring.

    Attributes:
        scenario: The alignment scenario (relative to ``diagrams/``): station, payloads,
            estimator, controller, operator point, start pose.
        alignment: YAML overrides of it (e.g. another platform, payload or pose).
        axes: The axes driven, among ``fx fy fz mx my mz``.
        sweep: Frequencies and windows.
        held: The held case's amplitudes.
        moving: The moving case.
        seed: Run k's load-cell noise is seeded ``seed + k``.
        quick: YAML overrides applied by ``--quick``.
    """

    scenario: str = "alignment.yaml"
    alignment: str = ""
    axes: list[str] = choice(list(AXES), AXES, many=True)
    sweep: SweepSettings = dataclasses.field(default_factory=SweepSettings)
    held: HeldCase = dataclasses.field(default_factory=HeldCase)
    moving: MovingCase = dataclasses.field(default_factory=MovingCase)
    seed: int = integer(1, ge=0, le=2**31 - 1)
    quick: str = ""

    def frequencies(self) -> np.ndarray:
        s = self.sweep
        if s.frequencies:
            return np.unique(np.asarray(s.frequencies, dtype=float))
        return sweep_frequencies(s.min_frequency, s.max_frequency, s.points_per_decade)

    def cases(self) -> list[str]:
        return ["held", "moving"] if self.moving.enabled else ["held"]


def load_bandwidth_experiment(filename, *, quick: bool = False, overrides: str | None = None) -> BandwidthScenario:
    """The experiment's scenario: defaults, the file, ``quick`` when asked, then ``--set``; checked whole.

    Raises:
        SpftInputError: naming the file and field.
    """
    from spft_drake.experiments.scenario import load_laid_over

    scenario, where = load_laid_over(
        BandwidthScenario, filename, "bandwidth experiment", quick=quick, overrides=overrides
    )
    check_scenario(scenario, where)
    return scenario


def check_scenario(scenario: BandwidthScenario, where) -> None:
    """Every field's range, then what ties them together (SpftInputError naming the field)."""
    raise_first_problem(scenario, path=where)
    s = scenario.sweep
    if not s.max_frequency > s.min_frequency:
        raise SpftInputError(
            f"{s.max_frequency!r} Hz must exceed sweep.min_frequency ({s.min_frequency!r} Hz)",
            path=where,
            field="sweep.max_frequency",
        )
    if not scenario.axes or len(set(scenario.axes)) != len(scenario.axes):
        raise SpftInputError(f"{scenario.axes!r}: give distinct axes among {list(AXES)}", path=where, field="axes")
    run = alignment_run(scenario, where)
    nyquist = 0.5 * run.station.sensors.sample_rate
    highest = float(scenario.frequencies()[-1])
    if not highest < nyquist:
        raise SpftInputError(
            f"{highest!r} Hz: the sensors sample at {2 * nyquist:g} Hz: accepted range (0, {nyquist:g}) Hz",
            path=where,
            field="sweep.frequencies" if s.frequencies else "sweep.max_frequency",
        )
    intention = run.scenario.estimator.intention
    for name, amplitude, threshold in (
        ("held.force", scenario.held.force, intention.force_threshold),
        ("held.torque", scenario.held.torque, intention.torque_threshold),
    ):
        if not amplitude <= IDLE_FRACTION * threshold:
            raise SpftInputError(
                f"{amplitude!r}: the intention must stay idle: accepted range (0, {IDLE_FRACTION * threshold:g}]"
                f" ({IDLE_FRACTION:g} x its threshold)",
                path=where,
                field=name,
            )
    if scenario.moving.enabled:
        _check_moving(scenario, run, where)


def _check_moving(scenario: BandwidthScenario, run, where) -> None:
    m = scenario.moving
    threshold = run.scenario.estimator.intention.force_threshold
    if not np.linalg.norm(m.direction) > 0.5:
        raise SpftInputError(
            f"{m.direction!r}: give a direction (a unit vector in P)", path=where, field="moving.direction"
        )
    if not m.push - m.force > threshold:
        raise SpftInputError(
            f"{m.push!r} N less the sine ({m.force!r} N) must stay above the force threshold ({threshold:g} N)",
            path=where,
            field="moving.push",
        )
    torque = IDLE_FRACTION * run.scenario.estimator.intention.torque_threshold
    if not m.torque <= torque:
        raise SpftInputError(f"{m.torque!r}: accepted range (0, {torque:g}] N·m", path=where, field="moving.torque")
    start, end = moving_travel(scenario, run)
    geometry = run.geometry
    for label, pose in (("start", start), ("end", end)):
        if not geometry.in_workspace(pose):
            raise SpftInputError(
                f"the moving case's {label} pose {np.round(pose - geometry.home_pose, 4).tolist()} (offset from home)"
                f" leaves the workspace (+-{geometry.workspace.half_widths.tolist()}): shorten the sweep's windows or"
                " move the start",
                path=where,
                field="moving.start_offset",
            )


def moving_speed(scenario: BandwidthScenario, run) -> float:
    """The moving case's steady speed, m/s: the admittance's gain times the push's excess over the threshold."""
    admittance = run.scenario.controller.admittance
    excess = scenario.moving.push - run.scenario.estimator.intention.force_threshold
    return min(admittance.translation_gain * excess, admittance.max_speed)


def moving_travel(scenario: BandwidthScenario, run) -> tuple[np.ndarray, np.ndarray]:
    """(start, end) poses of the longest moving run (the lowest frequency's)."""
    start = np.asarray(run.start_pose, dtype=float) + np.asarray(scenario.moving.start_offset, dtype=float)
    duration = max(run_duration(scenario, "moving", f)[0] for f in scenario.frequencies())
    u = np.asarray(scenario.moving.direction, dtype=float)
    end = start.copy()
    end[:3] += _rotation(start) @ (u / np.linalg.norm(u)) * moving_speed(scenario, run) * duration
    return start, end


def run_duration(scenario: BandwidthScenario, case: str, frequency: float) -> tuple[float, float, int]:
    """(simulated time, settle, whole periods) of one run."""
    settle = scenario.moving.settle if case == "moving" else scenario.sweep.settle
    periods = window_periods(frequency, scenario.sweep.periods, scenario.sweep.min_window)
    return settle + periods / frequency, settle, periods


def _scenario_path(scenario: BandwidthScenario) -> Path:
    path = Path(scenario.scenario)
    return path if path.is_absolute() else DIAGRAMS_DIR / path


#: What the experiment sets in the alignment scenario: the estimator at the sensors' rate, every sample logged.
def _estimator_overrides(sample_period: float) -> str:
    return (
        f"estimator: {{forward_kinematics: {{sample_period: {sample_period!r}, offset: 0.0}}}}\n"
        f"log_period: {sample_period!r}\n"
    )


def alignment_run(scenario: BandwidthScenario, where=None, *, case: str = "held", seed: int | None = None):
    """The alignment run the sweep drives (resolved; its calibration run replaced by the design model).

    ``case`` ``moving`` starts at ``moving.start_offset`` from the scenario's start; ``seed`` seeds the
    load cells' noise (None: the scenario's).
    """
    from pydrake.common.yaml import yaml_load_typed

    from spft_drake.alignment.calibration_first import design_calibrated
    from spft_drake.alignment.resolved_run import load_alignment_scenario, resolve_run
    from spft_drake.alignment.scenario import AlignmentScenario

    path = _scenario_path(scenario)
    alignment = load_alignment_scenario(path, overrides=scenario.alignment or None)
    if alignment.hardware or alignment.docking.enabled:
        raise SpftInputError("the sweep drives the simulated station, not docking nor hardware", path=path)
    period = 1.0 / alignment.station.sensors.sample_rate
    alignment = yaml_load_typed(schema=AlignmentScenario, data=_estimator_overrides(period), defaults=alignment)
    start = list(alignment.start_pose_offset)
    if case == "moving":
        start = (np.asarray(start) + np.asarray(scenario.moving.start_offset, dtype=float)).tolist()
    station = alignment.station
    if seed is not None:
        station = dataclasses.replace(station, sensors=dataclasses.replace(station.sensors, seed=int(seed)))
    alignment = dataclasses.replace(alignment, max_alignment_time=1.0, start_pose_offset=start, station=station)
    with tempfile.TemporaryDirectory() as folder:
        # The design data's model (no calibration run); the run keeps it, the file goes.
        return resolve_run(design_calibrated(alignment, Path(folder)), path=where)


def _rotation(pose) -> np.ndarray:
    from spft_drake.core.kinematics import rotation_matrix

    return rotation_matrix(np.asarray(pose, dtype=float)[3:])


def task_arguments(scenario: BandwidthScenario) -> tuple[list, list[str]]:
    """(arguments, labels): one run per case, axis and frequency, with the scenarios as text."""
    from pydrake.common.yaml import yaml_dump_typed

    text = yaml_dump_typed(scenario)
    arguments, labels = [], []
    for case in scenario.cases():
        for axis in scenario.axes:
            for f in scenario.frequencies():
                arguments.append((text, case, axis, float(f), scenario.seed + len(arguments)))
                labels.append(f"{case} {axis} {f:.3g} Hz")
    return arguments, labels


@functools.lru_cache(maxsize=4)
def _scenario_of(text: str) -> BandwidthScenario:
    from pydrake.common.yaml import yaml_load_typed

    return yaml_load_typed(schema=BandwidthScenario, data=text)


def drive_wrench(scenario: BandwidthScenario, run, case: str, axis: str, frequency: float):
    """(sine amplitudes (9,), constant (9,)) of the station's ``external_wrench`` [F_B, M_B, p_PoQ_P].

    Along P's axis at the operator point, P's orientation taken at the start pose (the
    platform translates, if it moves); the moving case's steady push in the constant.
    """
    R = _rotation(run.start_pose)
    k = AXES.index(axis)
    source = scenario.moving if case == "moving" else scenario.held
    e = np.zeros(3)
    e[k % 3] = 1.0
    amplitudes = np.zeros(9)
    amplitudes[3 * (k // 3) : 3 * (k // 3) + 3] = (source.force if k < 3 else source.torque) * (R @ e)
    constant = np.zeros(9)
    constant[6:] = run.operator_point
    if case == "moving":
        u = np.asarray(scenario.moving.direction, dtype=float)
        constant[:3] = R @ (u / np.linalg.norm(u)) * scenario.moving.push
    return amplitudes, constant


def _driven_diagram(run, amplitudes, constant, frequency: float):
    """The alignment diagram (no operator) with the sine plus constant on its ``external_wrench``; (diagram, inner)."""
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import Adder, ConstantVectorSource, Sine

    from spft_drake.alignment.builder import build_alignment_diagram

    builder = DiagramBuilder()
    inner = builder.AddSystem(build_alignment_diagram(run, with_operator=False))
    sine = builder.AddNamedSystem("drive_sine", Sine(amplitudes, np.full(9, 2 * np.pi * frequency), np.zeros(9), True))
    steady = builder.AddNamedSystem("drive_steady", ConstantVectorSource(constant))
    total = builder.AddNamedSystem("drive", Adder(2, 9))
    builder.Connect(sine.get_output_port(0), total.get_input_port(0))
    builder.Connect(steady.get_output_port(), total.get_input_port(1))
    builder.Connect(total.get_output_port(), inner.GetInputPort("external_wrench"))
    return builder.Build(), inner


def measure_point(argument) -> dict:
    """One run (a Dask task): ``(scenario YAML text, case, axis, frequency Hz, noise seed)``.

    Returns:
        The run's figures: gain and phase of the estimate with and without the inertial
        compensation against the truth on the driven axis, their noise spread, the window.
    """
    from pydrake.systems.analysis import Simulator

    from spft_drake.alignment.simulation import logged_signals

    text, case, axis, frequency, seed = argument
    wall0 = time.perf_counter()
    scenario = _scenario_of(text)
    run = alignment_run(scenario, case=case, seed=seed)
    amplitudes, constant = drive_wrench(scenario, run, case, axis, frequency)
    diagram, inner = _driven_diagram(run, amplitudes, constant, frequency)
    duration, settle, periods = run_duration(scenario, case, frequency)
    simulator = Simulator(diagram)
    simulator.Initialize()
    simulator.AdvanceTo(duration)
    logs = logged_signals(inner, simulator.get_context())
    t = logs["wrench_true"][0]
    window = (t >= settle - 1e-9) & (t < duration - 1e-9)
    k = AXES.index(axis)
    phasors, spread = {}, {}
    for name in ("wrench_true", "wrench_estimated", "wrench_gravity_compensated"):
        z, residual = sine_phasor(t[window], wrench_about_point(logs[name][1][window], run.operator_point), frequency)
        phasors[name], spread[name] = z[k], residual[k]
    samples = int(np.count_nonzero(window))
    out = {
        "case": case,
        "axis": axis,
        "frequency": frequency,
        "periods": periods,
        "window_s": periods / frequency,
        "samples": samples,
        "seed": seed,
        "true_amplitude": float(abs(phasors["wrench_true"])),
        "simulated_time": duration,
    }
    for key, name in (("", "wrench_estimated"), ("static_", "wrench_gravity_compensated")):
        ratio = phasors[name] / phasors["wrench_true"]
        std = float(phasor_noise(spread[name], samples, abs(phasors["wrench_true"])))
        out.update({f"{key}gain": float(abs(ratio)), f"{key}phase_deg": math.degrees(float(np.angle(ratio)))})
        out.update({f"{key}gain_std": std, f"{key}phase_std_deg": math.degrees(std)})
    out.update(_loop_figures(logs, window, case))
    out["wall_time"] = time.perf_counter() - wall0
    return out


def _loop_figures(logs, window, case: str) -> dict:
    """What the loop did in the window: the fraction of samples the intention was not as wanted, the speed."""
    from spft_drake.core.intention import Motion

    motion = logs["intention"][1][window, 0]
    wanted = float(Motion.TRANSLATE) if case == "moving" else float(Motion.IDLE)
    t, q = logs["pose_setpoint"][0][window], logs["pose_setpoint"][1][window]
    span = float(t[-1] - t[0]) if t.size > 1 else 0.0
    speed = float(np.linalg.norm(q[-1, :3] - q[0, :3]) / span) if span > 0 else 0.0
    return {"intention_off": float(np.mean(motion != wanted)), "speed": speed}
