"""The measurement driver: take the simulated station through poses and log its raw samples.

``measure_poses(scenario, poses, samples)`` builds the station, drives its
``limb_length_command`` through the poses (minimum-jerk moves in pose space,
``core.calibration_poses.move_setpoint``, sent as the nominal model's IK),
waits ``settle_time`` at each and logs the next ``samples`` readings of
``limb_lengths_measured`` and ``limb_forces_measured``: what an operator of
the real machine would log. Only the port contract drives and is read; the
true pose is read once per pose for evaluation.

Why this shape: the whole command is known before the run, so it is one
C++ ``TrajectorySource`` (a first-order hold through IK breakpoints every
``command_period`` during moves, constant while holding) and the two
readings are C++ loggers at the sample rate; the only Python in the loop is
the station's own sensor sampler. Every time is an integer number of sample
periods, so sample k of a window is the reading taken at tick k.

The rest of the module turns raw samples into what the experiments use:
per-pose means (``pose_means``) with their FK and ``G f``
(``evaluate_means``), the calibration from them (``identify``), and
per-sample FK + ``G f`` (``estimate_samples``).
"""

import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from spft_drake.core.calibration_poses import check_poses, move_duration, move_setpoint
from spft_drake.core.chain import estimate_batch
from spft_drake.core.gravity import GravityIdentification, identify_gravity
from spft_drake.core.kinematics import FkStatus, forward_kinematics, inverse_kinematics
from spft_drake.core.wrench import leg_wrench
from spft_drake.experiments.scenario import MotionConfig
from spft_drake.stations.scenario import StationScenario
from spft_drake.stations.stewart_station import MakeStewartStation, initial_pose, nominal_geometry

#: Seconds of wall time between progress lines.
PROGRESS_INTERVAL = 5.0

_SOLVED = (FkStatus.OK, FkStatus.OUTSIDE_WORKSPACE)


@dataclass(frozen=True)
class PoseSamples:
    """Raw samples logged at each pose of a run.

    Attributes:
        poses: Commanded poses, (n, 6), m and rad.
        lengths: Per pose, the measured limb lengths (N_j, 6), m.
        forces: Per pose, the measured limb forces (N_j, 6), N, tension positive.
        times: Per pose, the sample times (N_j,), s.
        true_poses: The platform's true pose at the end of each window (n, 6)
            (simulation only: for evaluation, never for estimation).
        noise_seed: The load-cell noise seed of the run.
        simulated_time: Simulated seconds.
        wall_time: Wall-clock seconds of the simulation.
    """

    poses: np.ndarray
    lengths: list
    forces: list
    times: list
    true_poses: np.ndarray
    noise_seed: int
    simulated_time: float
    wall_time: float

    def __len__(self) -> int:
        return self.poses.shape[0]

    def subset(self, indices) -> "PoseSamples":
        """The samples of some poses only (same run)."""
        idx = [int(i) for i in indices]
        return dataclasses.replace(
            self,
            poses=self.poses[idx],
            lengths=[self.lengths[i] for i in idx],
            forces=[self.forces[i] for i in idx],
            times=[self.times[i] for i in idx],
            true_poses=self.true_poses[idx],
        )


@dataclass(frozen=True)
class _Plan:
    """Integer sample ticks of each pose's window, and the command trajectory."""

    windows: list  # (first tick, last tick) per pose, inclusive
    breakpoints: np.ndarray  # (k,) s
    lengths: np.ndarray  # (k, 6) m


def _plan(geometry, start, poses, samples, motion: MotionConfig, dt: float) -> _Plan:
    settle = int(round(motion.settle_time / dt))
    times, commands, windows = [0.0], [start], []
    tick, q_prev = 0, np.asarray(start, dtype=float)
    for q, n in zip(poses, samples, strict=True):
        T = move_duration(q_prev, q, motion.max_speed, motion.max_angular_speed, min_duration=motion.min_move_time)
        move_ticks = int(math.ceil(T / dt - 1e-9)) if T > 0 else 0
        if move_ticks > 0:
            T_move = move_ticks * dt
            k = max(1, int(math.ceil(T_move / motion.command_period - 1e-9)))
            t_local = np.linspace(0.0, T_move, k + 1)
            path, _ = move_setpoint(q_prev, q, T_move, t_local)
            # Hold up to the move's start (the first point repeats the last command).
            if tick * dt > times[-1]:
                times.append(tick * dt)
                commands.append(q_prev)
            times.extend((tick * dt + t_local[1:]).tolist())
            commands.extend(path[1:])
        tick += move_ticks + settle
        windows.append((tick + 1, tick + int(n)))
        tick += int(n)
        q_prev = np.asarray(q, dtype=float)
    t_end = tick * dt
    if t_end > times[-1]:
        times.append(t_end)
        commands.append(q_prev)
    if len(times) == 1:
        times.append(times[0] + dt)
        commands.append(q_prev)
    commands = np.array(commands, dtype=float)
    return _Plan(windows, np.array(times), geometry.readings_from_lengths(inverse_kinematics(geometry, commands)))


def measure_poses(
    scenario: StationScenario,
    poses,
    samples: int | Sequence[int],
    *,
    motion: MotionConfig | None = None,
    noise_seed: int | None = None,
    progress: Callable[[str], None] | None = None,
    label: str = "measure",
) -> PoseSamples:
    """Drive the simulated station through ``poses`` and log ``samples`` readings at each.

    Args:
        scenario: The station to build (payloads, fixtures, sensors, as-built errors).
        poses: Absolute poses [x, y, z, alpha, beta, gamma], (n, 6), inside the
            workspace and strokes of the nominal model.
        samples: Readings to log at each pose (one number, or one per pose).
        motion: Move speeds and settling; defaults if None.
        noise_seed: Load-cell noise seed of this run (``sensors.seed``
            if None); give each run of an experiment its own.
        progress: Called with a line of text every few seconds (None: silent).
        label: Prefix of the progress lines.

    Returns:
        The raw samples of each pose.

    Raises:
        ValueError: a pose outside the workspace or strokes, a bad sample count.
    """
    motion = MotionConfig() if motion is None else motion
    geometry = nominal_geometry(scenario)
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    check_poses(geometry, poses)
    n = poses.shape[0]
    counts = np.broadcast_to(np.asarray(samples), (n,)).astype(int)
    if np.any(counts < 1):
        raise ValueError(f"every pose needs at least one sample, got {counts.tolist()}")
    seed = scenario.sensors.seed if noise_seed is None else int(noise_seed)
    station_scenario = dataclasses.replace(scenario, sensors=dataclasses.replace(scenario.sensors, seed=seed))
    dt = 1.0 / scenario.sensors.sample_rate
    plan = _plan(geometry, initial_pose(scenario), poses, counts, motion, dt)

    builder = DiagramBuilder()
    station = builder.AddSystem(MakeStewartStation(station_scenario))
    command = builder.AddNamedSystem(
        "limb_length_command_source",
        TrajectorySource(PiecewisePolynomial.FirstOrderHold(plan.breakpoints, plan.lengths.T)),
    )
    builder.Connect(command.get_output_port(), station.GetInputPort("limb_length_command"))
    length_log = LogVectorOutput(station.GetOutputPort("limb_lengths_measured"), builder, dt)
    force_log = LogVectorOutput(station.GetOutputPort("limb_forces_measured"), builder, dt)
    diagram = builder.Build()
    diagram.set_name("measurement_run")

    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    station_context = station.GetMyContextFromRoot(context)
    lengths_out, forces_out, times_out = [], [], []
    true_poses = np.zeros((n, 6))
    say = progress or (lambda _line: None)
    wall0 = time.perf_counter()
    last_report = wall0
    simulator.Initialize()
    for j, (first, last) in enumerate(plan.windows):
        simulator.AdvanceTo(last * dt)
        parts = []
        for log_sink in (length_log, force_log):
            log = log_sink.FindMutableLog(context)
            ticks = np.rint(log.sample_times() / dt).astype(np.int64)
            keep = (ticks >= first) & (ticks <= last)
            parts.append((log.sample_times()[keep].copy(), log.data()[:, keep].T.copy()))
            log.Clear()
        (t_l, lengths), (_t_f, forces) = parts
        if lengths.shape[0] != last - first + 1 or forces.shape[0] != lengths.shape[0]:
            raise RuntimeError(f"pose {j}: logged {lengths.shape[0]} samples, expected {last - first + 1}")
        lengths_out.append(lengths)
        forces_out.append(forces)
        times_out.append(t_l)
        true_poses[j] = station.GetOutputPort("platform_pose_true").Eval(station_context)
        now = time.perf_counter()
        if now - last_report >= PROGRESS_INTERVAL or j == n - 1:
            last_report = now
            say(f"  {label}: pose {j + 1}/{n}, simulated {context.get_time():.1f} s in {now - wall0:.1f} s wall")
    wall = time.perf_counter() - wall0
    return PoseSamples(
        poses=poses.copy(),
        lengths=lengths_out,
        forces=forces_out,
        times=times_out,
        true_poses=true_poses,
        noise_seed=seed,
        simulated_time=float(context.get_time()),
        wall_time=wall,
    )


def planned_time(scenario: StationScenario, poses, samples, motion: MotionConfig | None = None) -> float:
    """Simulated seconds ``measure_poses`` will take for these poses (what progress can promise)."""
    motion = MotionConfig() if motion is None else motion
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    counts = np.broadcast_to(np.asarray(samples), (poses.shape[0],)).astype(int)
    dt = 1.0 / scenario.sensors.sample_rate
    plan = _plan(nominal_geometry(scenario), initial_pose(scenario), poses, counts, motion, dt)
    return plan.windows[-1][1] * dt


# --------------------------------------------------------------------------- from samples to wrenches


@dataclass(frozen=True)
class PoseMeans:
    """Per-pose means of a run, with FK and G f of each (as ``spft calibrate`` does offline).

    Attributes:
        lengths: Mean limb lengths (n, 6), m.
        forces: Mean limb forces (n, 6), N.
        poses: FK of the mean lengths (n, 6); NaN where FK found no pose.
        wrenches: Raw G f of the mean forces at those poses (n, 6), N and N·m.
    """

    lengths: np.ndarray
    forces: np.ndarray
    poses: np.ndarray
    wrenches: np.ndarray

    def rows(self, index) -> "PoseMeans":
        """The means of some poses only (a slice or indices)."""
        return PoseMeans(self.lengths[index], self.forces[index], self.poses[index], self.wrenches[index])


def pose_means(geometry, samples: PoseSamples) -> PoseMeans:
    """Average each pose's samples, then FK + G f of the means (warm-started at the commanded pose)."""
    lengths = np.array([x.mean(axis=0) for x in samples.lengths])
    forces = np.array([f.mean(axis=0) for f in samples.forces])
    poses = np.full(lengths.shape, np.nan)
    for j in range(lengths.shape[0]):
        fk = forward_kinematics(geometry, geometry.lengths_from_readings(lengths[j]), samples.poses[j])
        if fk.status in _SOLVED:
            poses[j] = fk.pose
    wrenches = np.full(lengths.shape, np.nan)
    solved = np.all(np.isfinite(poses), axis=1)
    if np.any(solved):
        wrenches[solved] = leg_wrench(geometry, poses[solved], forces[solved])
    return PoseMeans(lengths, forces, poses, wrenches)


def identify(geometry, means: PoseMeans, *, model: str = "paper") -> GravityIdentification:
    """The gravity model from unloaded per-pose means (eq. 15).

    Raises:
        RuntimeError: a pose without an FK solution.
        ValueError: from ``identify_gravity`` (ill-posed poses, unknown model).
    """
    bad = np.flatnonzero(~np.all(np.isfinite(means.wrenches), axis=1))
    if bad.size:
        raise RuntimeError(f"calibration pose {int(bad[0])}: FK found no pose for its mean lengths")
    return identify_gravity(means.poses, means.wrenches, model=model, geometry=geometry)


def estimate_samples(geometry, lengths, forces) -> tuple[np.ndarray, np.ndarray]:
    """Per-sample FK + raw G f, (N, 6) each.

    A pose FK puts just outside the workspace box is kept: at a pose on the
    box's edge the quantised encoders can put it a few micrometres out.

    Raises:
        RuntimeError: a sample without an FK solution.
    """
    result = estimate_batch(geometry, lengths, forces)
    solved = np.array([s in _SOLVED for s in result.status], dtype=bool)
    if not np.all(solved):
        k = int(np.flatnonzero(~solved)[0])
        raise RuntimeError(f"sample {k}: forward kinematics gave {result.status[k].value}")
    return result.poses, result.wrenches
