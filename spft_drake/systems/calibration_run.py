"""The gravity calibration run as a LeafSystem (the paper's eq. 15 procedure).

Before alignment the unloaded platform is driven through n poses
(``spft_drake.core.calibration_poses``); at each it waits to settle, averages
the limb lengths and forces, and after the last one FK + ``G f`` of each
pose's means go to ``identify_gravity``. The result is latched and offered on
``gravity_model_update`` (the input of the same name of
``GravityCompensationSystem``), then the platform returns to a final pose and
holds. The system reads and drives only the station port contract, so it runs
unchanged against the hardware interface.

Cost: one Python call per period (the discrete update); every output is a
state output port, read without a Python call. Per call the work is an IK
while moving, one vector add while averaging, nothing while settling or done;
the identification (FK of n means and one least squares) runs once.
"""

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from spft_drake.core.calibration_poses import calibration_poses, check_poses, move_duration
from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.gravity import MODEL_KINDS, GravityIdentification, identify_gravity, save_calibration
from spft_drake.core.kinematics import FkStatus, forward_kinematics
from spft_drake.core.wrench import leg_wrench
from spft_drake.schema import number
from spft_drake.systems.gravity_compensation import GRAVITY_MODEL_UPDATE_SIZE, gravity_model_update_vector

#: ``calibration_progress[CALIBRATION_PROGRESS_PHASE]`` codes.
PHASE_START = 0  # waiting for a first measurement that FK can solve
PHASE_MOVE = 1  # moving to pose ``CALIBRATION_PROGRESS_POSE``
PHASE_SETTLE = 2  # holding it, waiting ``settle_time``
PHASE_AVERAGE = 3  # holding it, summing ``average_time`` of samples
PHASE_RETURN = 4  # all poses taken; moving to the final pose
PHASE_DONE = 5  # at the final pose, holding; ``calibration_active`` = 0
PHASE_NAMES = {
    PHASE_START: "start",
    PHASE_MOVE: "move",
    PHASE_SETTLE: "settle",
    PHASE_AVERAGE: "average",
    PHASE_RETURN: "return",
    PHASE_DONE: "done",
}

#: ``calibration_progress[CALIBRATION_PROGRESS_STATUS]`` codes.
STATUS_RUNNING = 0  # poses still being taken
STATUS_IDENTIFIED = 1  # w and C identified; ``gravity_model_update`` is valid
STATUS_FAILED_IDENTIFICATION = 2  # identify_gravity refused the data (ill-posed, w <= 0, ...)
STATUS_FAILED_MEASUREMENT = 3  # a pose had no finite sample, or FK found no pose for its mean lengths
STATUS_NAMES = {
    STATUS_RUNNING: "running",
    STATUS_IDENTIFIED: "identified",
    STATUS_FAILED_IDENTIFICATION: "failed: identification",
    STATUS_FAILED_MEASUREMENT: "failed: measurement",
}

#: Layout of the ``calibration_progress`` output.
CALIBRATION_PROGRESS_POSE = 0  # pose being moved to or measured, 0..n-1; n once all are taken
CALIBRATION_PROGRESS_PHASE = 1  # PHASE_* code
CALIBRATION_PROGRESS_STATUS = 2  # STATUS_* code
CALIBRATION_PROGRESS_SIZE = 3

_SOLVED = (FkStatus.OK, FkStatus.OUTSIDE_WORKSPACE)

# Layout of the private sequence state group.
# _SEQ_T0 is the start time of a move, or the end time of a settle.
_SEQ_PHASE, _SEQ_POSE, _SEQ_T0, _SEQ_DURATION, _SEQ_STATUS = range(5)
_SEQ_SIZE = 5
# Layout of the private sums group: sum of lengths (6), of forces (6), finite samples, updates.
_SUM_SAMPLES, _SUM_UPDATES = 12, 13
_SUM_SIZE = 14


@dataclass
class CalibrationRunConfig:
    """Numbers of the calibration run.

    Attributes:
        period: Period of the discrete update, s: the station's sample period
            (1 ms), so each sample is averaged once.
        settle_time: Hold at each pose before averaging, s.
        average_time: Averaging window at each pose, s (0.2 s of 1 kHz
            samples = 200 samples).
        max_speed: Bound on the speed of o1 during moves, m/s.
        max_angular_speed: Bound on the platform's angular speed during moves, rad/s.
        min_move_time: Floor on each move's duration, s.
    """

    period: float = number(1e-3, gt=0.0, le=1.0, unit="s")
    settle_time: float = number(0.3, ge=0.0, le=60.0, unit="s")
    average_time: float = number(0.2, gt=0.0, le=60.0, unit="s")
    max_speed: float = number(0.03, gt=0.0, le=1.0, unit="m/s")
    max_angular_speed: float = number(0.06, gt=0.0, le=2.0, unit="rad/s")
    min_move_time: float = number(0.0, ge=0.0, le=60.0, unit="s")

    def __post_init__(self):
        for name in ("period", "max_speed", "max_angular_speed"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be positive and finite, got {value!r}")
        for name in ("settle_time", "average_time", "min_move_time"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be non-negative and finite, got {value!r}")

    @property
    def settle_samples(self) -> int:
        """Updates spent settling at each pose."""
        return int(round(self.settle_time / self.period))

    @property
    def average_samples(self) -> int:
        """Updates averaged at each pose (at least one)."""
        return max(1, int(round(self.average_time / self.period)))


@dataclass(frozen=True)
class CalibrationData:
    """What the run measured at each pose.

    Attributes:
        mean_lengths: Mean measured limb lengths, (n, 6), m (NaN: no sample).
        mean_forces: Mean measured limb forces, (n, 6), N, tension positive.
        samples: Finite samples averaged at each pose, (n,).
        poses: FK of the mean lengths, (n, 6) (NaN where FK failed).
        wrenches: G f of the mean forces at those poses, (n, 6).
    """

    mean_lengths: np.ndarray
    mean_forces: np.ndarray
    samples: np.ndarray
    poses: np.ndarray
    wrenches: np.ndarray


class CalibrationRun(LeafSystem):
    """Drives the unloaded platform through calibration poses and identifies w and C.

    .. pydrake_system::

        name: calibration_run
        input_ports:
        - limb_lengths_measured
        - limb_forces_measured
        output_ports:
        - limb_length_command
        - gravity_model_update
        - calibration_active
        - calibration_progress
        - X_BP_setpoint

    Inputs are the station's ``limb_lengths_measured`` (6, m) and
    ``limb_forces_measured`` (6, N, tension positive). Outputs, all state:

    - ``limb_length_command`` (6, m): IK of the set-point, for the station.
    - ``gravity_model_update`` (5): [valid, w, C_x, C_y, C_z] (N, m in P),
      valid = 0 until identified, 1 after (``GravityCompensationSystem``'s
      input of the same name).
    - ``calibration_active`` (1): 1 until the run is over and the platform
      holds at the final pose, then 0 (also after a failure: see
      ``calibration_progress``). The alignment controller holds while it is 1.
    - ``calibration_progress`` (3): [pose index, phase, status], the
      ``CALIBRATION_PROGRESS_*`` layout, ``PHASE_*`` and ``STATUS_*`` codes.
    - ``X_BP_setpoint`` (6): the set-point pose [x, y, z, alpha, beta, gamma].

    Sequence (a periodic discrete update every ``config.period``, and one at
    initialization): START until FK solves the measured lengths, which gives
    the start pose; then per pose MOVE (minimum-jerk in pose space within
    ``max_speed`` and ``max_angular_speed``), SETTLE (``settle_samples``
    updates), AVERAGE (sums of the next ``average_samples`` finite samples of
    lengths and forces, kept in state); after the last pose FK + ``G f`` of
    each pose's means (as ``spft calibrate`` does offline) and
    ``identify_gravity``, latched into ``gravity_model_update``; RETURN to
    the final pose, DONE. A failure (no finite sample, no FK solution,
    identification refused) is reported in ``calibration_progress``
    (status), never raised: the run still returns and ends, valid stays 0.

    Samples are read one update after the station took them (its outputs are
    state, like these), so each 1 kHz sample is counted once when ``period``
    is the station's sample period. Until the first measurement is read the
    command is IK of ``initial_pose``: give the pose the platform starts at
    (a simulated station's first sample exists only after its first update).

    After a simulation, ``get_identification(context)`` gives the full
    ``GravityIdentification`` (standard errors, residuals) recomputed from
    the per-pose means in the Context, and ``save_calibration(context, path)``
    writes it as a calibration file (atomically); the simulation itself has
    no side effects.
    """

    def __init__(
        self,
        geometry: PlatformGeometry,
        config: CalibrationRunConfig | None = None,
        poses=None,
        *,
        final_pose=None,
        initial_pose=None,
        gravity_model: str = "paper",
        command_reference=None,
        start_done: bool = False,
    ):
        """Builds the system.

        Args:
            geometry: The platform (the estimator's nominal model).
            config: Timing and speed bounds; defaults if None.
            poses: Calibration poses (n, 6), n >= 3, inside the workspace and
                strokes; ``calibration_poses(geometry)`` if None.
            final_pose: Pose to return to and hold when done (the alignment's
                start pose); the home pose if None.
            initial_pose: Pose the command holds before the first measurement
                has been read; the home pose if None.
            gravity_model: Which model to identify: "paper" (w, C) or
                "extended" (also the legs' weight and the load-cell offsets).
            command_reference: Limb lengths (6, m) the output
                ``limb_length_command_offset`` is taken from: the command
                minus these while the run is active, exactly zero once it is
                done. Added (in C++) to the command of a controller that
                holds at these lengths during the run, it hands the station
                over without a Python selector per step. None: no such port.
            start_done: Start as a run already done (inactive, offset zero):
                a calibration on demand, started by ``restart``.

        Raises:
            ValueError: bad poses or config.
        """
        super().__init__()
        config = CalibrationRunConfig() if config is None else config
        config.__post_init__()  # the fields may have been changed after construction
        poses = calibration_poses(geometry) if poses is None else np.array(poses, dtype=float)
        check_poses(geometry, poses)
        if poses.shape[0] < 3:
            raise ValueError(f"the gravity model needs at least 3 poses, got {poses.shape[0]}")
        final_pose = geometry.home_pose if final_pose is None else np.array(final_pose, dtype=float)
        initial_pose = geometry.home_pose if initial_pose is None else np.array(initial_pose, dtype=float)
        check_poses(geometry, final_pose[None, :])
        if initial_pose.shape != (6,) or not np.all(np.isfinite(initial_pose)):
            raise ValueError(f"initial_pose must be 6 finite numbers, got {initial_pose!r}")
        if gravity_model not in MODEL_KINDS:
            raise ValueError(f"unknown gravity model {gravity_model!r}; accepted: {', '.join(MODEL_KINDS)}")
        self._gravity_model = gravity_model
        self._geometry = geometry
        # IK per update while moving, from plain arrays: L = [A 1] [R^T; M^T] - B.
        self._Ah = np.ascontiguousarray(np.hstack([np.asarray(geometry.A, dtype=float), np.ones((6, 1))]))
        self._B = np.array(geometry.B, dtype=float)
        self._encoder_offsets = np.array(geometry.encoder_offsets) if geometry.has_encoder_offsets else None
        self._config = config
        self._poses = poses
        self._final_pose = final_pose
        self._n = poses.shape[0]
        self._settle_samples = config.settle_samples
        self._average_samples = config.average_samples
        # Tolerance of time comparisons: update times are multiples of the period.
        self._half_period = 0.5 * config.period

        self._lengths_port = self.DeclareVectorInputPort("limb_lengths_measured", 6)
        self._forces_port = self.DeclareVectorInputPort("limb_forces_measured", 6)

        seq = np.zeros(_SEQ_SIZE)
        seq[_SEQ_PHASE], seq[_SEQ_STATUS] = PHASE_DONE if start_done else PHASE_START, STATUS_RUNNING
        self._seq_index = self.DeclareDiscreteState(BasicVector(seq))
        # Move from (6) and to (6) poses.
        self._move_index = self.DeclareDiscreteState(BasicVector(np.concatenate([initial_pose, initial_pose])))
        # At the pose being averaged: sums of lengths (6) and forces (6), finite samples, updates.
        self._sums_index = self.DeclareDiscreteState(_SUM_SIZE)
        # Per-pose [mean lengths, mean forces, samples], (n, 13) row-major.
        self._means_index = self.DeclareDiscreteState(BasicVector(np.full(13 * self._n, np.nan)))
        self._setpoint_index = self.DeclareDiscreteState(BasicVector(initial_pose))
        self._command_index = self.DeclareDiscreteState(BasicVector(self._lengths(initial_pose)))
        self._update_index = self.DeclareDiscreteState(GRAVITY_MODEL_UPDATE_SIZE)
        self._active_index = self.DeclareDiscreteState(BasicVector([0.0 if start_done else 1.0]))
        progress = np.zeros(CALIBRATION_PROGRESS_SIZE)
        progress[CALIBRATION_PROGRESS_PHASE] = PHASE_DONE if start_done else PHASE_START
        self._progress_index = self.DeclareDiscreteState(BasicVector(progress))

        self._has_reference = command_reference is not None
        reference = np.zeros(6) if command_reference is None else np.array(command_reference, dtype=float)
        if reference.shape != (6,) or not np.all(np.isfinite(reference)):
            raise ValueError(f"command_reference must be 6 finite lengths, got {command_reference!r}")
        # Where the run ends and what its offset is taken from: state, so that ``restart`` can move them.
        self._ends_index = self.DeclareDiscreteState(BasicVector(np.concatenate([final_pose, reference])))
        if self._has_reference:
            offset = np.zeros(6) if start_done else self._lengths(initial_pose) - reference
            self._offset_index = self.DeclareDiscreteState(BasicVector(offset))
            self.DeclareStateOutputPort("limb_length_command_offset", self._offset_index)
        self._command_port = self.DeclareStateOutputPort("limb_length_command", self._command_index)
        self._update_port = self.DeclareStateOutputPort("gravity_model_update", self._update_index)
        self._active_port = self.DeclareStateOutputPort("calibration_active", self._active_index)
        self._progress_port = self.DeclareStateOutputPort("calibration_progress", self._progress_index)
        self._setpoint_port = self.DeclareStateOutputPort("X_BP_setpoint", self._setpoint_index)

        self.DeclareInitializationDiscreteUpdateEvent(self._Update)
        self.DeclarePeriodicDiscreteUpdateEvent(config.period, 0.0, self._Update)
        self.set_name("calibration_run")

    # -- accessors ------------------------------------------------------------

    @property
    def config(self) -> CalibrationRunConfig:
        return self._config

    @property
    def poses(self) -> np.ndarray:
        """The calibration poses (n, 6) (a copy)."""
        return self._poses.copy()

    @property
    def final_pose(self) -> np.ndarray:
        """The constructor's final pose (a ``restart`` sets its own in the Context)."""
        return self._final_pose.copy()

    def phase(self, context) -> int:
        """The PHASE_* code in this system's ``context``."""
        return int(context.get_discrete_state(self._seq_index).get_value()[_SEQ_PHASE])

    def status(self, context) -> int:
        """The STATUS_* code in this system's ``context``."""
        return int(context.get_discrete_state(self._seq_index).get_value()[_SEQ_STATUS])

    def is_done(self, context) -> bool:
        """True once the run is over and holds at the final pose."""
        return self.phase(context) == PHASE_DONE

    def get_calibration_data(self, context) -> CalibrationData:
        """The per-pose means in ``context``, with FK and G f of each.

        Raises:
            RuntimeError: the run has not yet averaged every pose.
        """
        if self.phase(context) not in (PHASE_RETURN, PHASE_DONE):
            seq = context.get_discrete_state(self._seq_index).get_value()
            raise RuntimeError(
                f"the calibration run has not taken all poses yet (pose {int(seq[_SEQ_POSE])} of {self._n},"
                f" phase {PHASE_NAMES[int(seq[_SEQ_PHASE])]})"
            )
        rows = context.get_discrete_state(self._means_index).get_value().reshape(self._n, 13)
        return self._evaluate_means(rows)

    def get_identification(self, context) -> GravityIdentification:
        """The full identification (standard errors, residuals), recomputed from ``context``.

        The same computation as the one latched into ``gravity_model_update``.

        Raises:
            RuntimeError: the run has not averaged every pose, or a pose has
                no usable measurement.
            ValueError: ``identify_gravity`` refused the data.
        """
        data = self.get_calibration_data(context)
        bad = np.flatnonzero(~np.all(np.isfinite(data.wrenches), axis=1))
        if bad.size:
            raise RuntimeError(f"pose {int(bad[0])} has no usable measurement (no finite sample or no FK solution)")
        return identify_gravity(data.poses, data.wrenches, model=self._gravity_model, geometry=self._geometry)

    def failure_reason(self, context) -> str | None:
        """Why the run could not identify (one line), or None while it runs or once it has identified."""
        status = self.status(context)
        if status not in (STATUS_FAILED_IDENTIFICATION, STATUS_FAILED_MEASUREMENT):
            return None
        try:
            self.get_identification(context)
        except (RuntimeError, ValueError, np.linalg.LinAlgError) as e:
            return " ".join(str(e).split())
        return STATUS_NAMES[status]

    def save_calibration(self, context, path: Path | str) -> GravityIdentification:
        """Write the identification in ``context`` as a calibration YAML file, atomically.

        Call it after the simulation (or the machine) has run past the
        identification (``gravity_model_update`` valid). Nothing is written
        when it raises: an old file stays as it was.

        Returns:
            The identification written.

        Raises:
            As ``get_identification``; OSError from writing.
        """
        identification = self.get_identification(context)
        save_calibration(Path(path), identification)
        return identification

    def restart(self, context, *, final_pose, command_reference) -> None:
        """Start the tour again from where the platform is held ("calibrate now").

        Sets this system's ``context`` (between two steps of a simulation)
        to a run that moves from ``final_pose`` to the first calibration pose
        now, takes every pose, and ends back at ``final_pose``, handing the
        station back to a controller that holds ``command_reference`` there:
        the controller's held set-point and the command it sends. The
        command is continuous: the first move starts from that set-point
        (not from a measured pose, which would step the command by the legs'
        sag). The gravity model in force is kept until the new one is
        identified (a failed run leaves it).

        Raises:
            ValueError: the run has no ``limb_length_command_offset`` (built
                without ``command_reference``), or a bad pose or reference.
        """
        if not self._has_reference:
            raise ValueError("restart needs a run built with command_reference (the command hand-over)")
        final_pose = np.array(final_pose, dtype=float)
        reference = np.array(command_reference, dtype=float)
        check_poses(self._geometry, final_pose[None, :])
        if reference.shape != (6,) or not np.all(np.isfinite(reference)):
            raise ValueError(f"command_reference must be 6 finite lengths, got {command_reference!r}")
        state = context.get_mutable_discrete_state()
        seq = np.zeros(_SEQ_SIZE)
        seq[_SEQ_STATUS] = STATUS_RUNNING
        self._begin_move(state, seq, context.get_time(), final_pose, self._poses[0], PHASE_MOVE)
        state.set_value(self._seq_index, seq)
        state.set_value(self._ends_index, np.concatenate([final_pose, reference]))
        state.set_value(self._sums_index, np.zeros(_SUM_SIZE))
        state.set_value(self._means_index, np.full(13 * self._n, np.nan))
        state.set_value(self._setpoint_index, final_pose)
        command = self._lengths(final_pose)
        state.set_value(self._command_index, command)
        state.set_value(self._offset_index, command - reference)
        state.set_value(self._active_index, np.array([1.0]))
        self._set_progress(state, seq)

    # -- update ----------------------------------------------------------------

    def _lengths(self, q) -> np.ndarray:
        """The command at pose q: inverse_kinematics(geometry, q) in a third of its time, plus the
        encoder offsets (the servo closes on the encoders)."""
        x, y, z, a, b, c = (float(v) for v in q)
        ca, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c)
        T = np.array(
            (
                (ca * cb, sa * cb, -sb),
                (ca * sb * sc - sa * cc, sa * sb * sc + ca * cc, cb * sc),
                (ca * sb * cc + sa * sc, sa * sb * cc - ca * sc, cb * cc),
                (x, y, z),
            )
        )
        L = self._Ah @ T
        L -= self._B
        lengths = np.sqrt((L * L).sum(axis=1))
        return lengths + self._encoder_offsets if self._encoder_offsets is not None else lengths

    def _evaluate_means(self, rows) -> CalibrationData:
        lengths, forces, samples = rows[:, 0:6], rows[:, 6:12], rows[:, 12]
        poses = np.full((self._n, 6), np.nan)
        for j in range(self._n):
            if not np.all(np.isfinite(rows[j])):
                continue
            fk = forward_kinematics(self._geometry, self._geometry.lengths_from_readings(lengths[j]), self._poses[j])
            if fk.status in _SOLVED:
                poses[j] = fk.pose
        wrenches = np.full((self._n, 6), np.nan)
        solved = np.all(np.isfinite(poses), axis=1)
        if np.any(solved):
            wrenches[solved] = leg_wrench(self._geometry, poses[solved], forces[solved])
        return CalibrationData(
            mean_lengths=lengths.copy(),
            mean_forces=forces.copy(),
            samples=samples.copy(),
            poses=poses,
            wrenches=wrenches,
        )

    def _begin_move(self, discrete_state, seq, t, q_from, q_to, phase):
        c = self._config
        seq[_SEQ_PHASE] = phase
        seq[_SEQ_T0] = t
        seq[_SEQ_DURATION] = move_duration(q_from, q_to, c.max_speed, c.max_angular_speed, min_duration=c.min_move_time)
        discrete_state.set_value(self._move_index, np.concatenate([q_from, q_to]))

    def _set_progress(self, discrete_state, seq):
        discrete_state.set_value(self._progress_index, np.array([seq[_SEQ_POSE], seq[_SEQ_PHASE], seq[_SEQ_STATUS]]))

    def _identify(self, discrete_state, seq, rows):
        data = self._evaluate_means(rows)
        if not np.all(np.isfinite(data.wrenches)):
            seq[_SEQ_STATUS] = STATUS_FAILED_MEASUREMENT
            return
        try:
            identification = identify_gravity(
                data.poses, data.wrenches, model=self._gravity_model, geometry=self._geometry
            )
        except (ValueError, np.linalg.LinAlgError):
            seq[_SEQ_STATUS] = STATUS_FAILED_IDENTIFICATION
            return
        discrete_state.set_value(self._update_index, gravity_model_update_vector(identification.model))
        seq[_SEQ_STATUS] = STATUS_IDENTIFIED

    def _finish_pose(self, context, discrete_state, seq, sums, t):
        k = int(seq[_SEQ_POSE])
        count = sums[_SUM_SAMPLES]
        row = np.concatenate([sums[0:12] / count, [count]]) if count > 0 else np.full(13, np.nan)
        means = context.get_discrete_state(self._means_index).get_value().copy()
        means[13 * k : 13 * (k + 1)] = row
        discrete_state.set_value(self._means_index, means)
        seq[_SEQ_POSE] = k + 1
        if k + 1 < self._n:
            self._begin_move(discrete_state, seq, t, self._poses[k], self._poses[k + 1], PHASE_MOVE)
        else:
            self._identify(discrete_state, seq, means.reshape(self._n, 13))
            final = context.get_discrete_state(self._ends_index).get_value()[0:6]
            self._begin_move(discrete_state, seq, t, self._poses[k], final, PHASE_RETURN)
        discrete_state.set_value(self._seq_index, seq)
        self._set_progress(discrete_state, seq)

    def _set_command(self, context, discrete_state, lengths):
        discrete_state.set_value(self._command_index, lengths)
        if self._has_reference:
            reference = context.get_discrete_state(self._ends_index).get_value()[6:12]
            discrete_state.set_value(self._offset_index, lengths - reference)

    def _Update(self, context, discrete_state):
        # discrete_state arrives holding the current state: groups not set
        # here keep their values.
        seq = context.get_discrete_state(self._seq_index).get_value()
        phase = seq[_SEQ_PHASE]
        if phase == PHASE_DONE:
            return EventStatus.DidNothing()
        t = context.get_time()
        if phase == PHASE_SETTLE:
            if t < seq[_SEQ_T0] - self._half_period:
                return EventStatus.DidNothing()
            seq = seq.copy()
            seq[_SEQ_PHASE] = PHASE_AVERAGE
            discrete_state.set_value(self._sums_index, np.zeros(_SUM_SIZE))
            discrete_state.set_value(self._seq_index, seq)
            self._set_progress(discrete_state, seq)
            return EventStatus.Succeeded()
        if phase == PHASE_AVERAGE:
            sums = context.get_discrete_state(self._sums_index).get_value().copy()
            lengths = self._lengths_port.Eval(context)
            forces = self._forces_port.Eval(context)
            sums[_SUM_UPDATES] += 1.0
            if math.isfinite(lengths.sum() + forces.sum()):
                sums[0:6] += lengths
                sums[6:12] += forces
                sums[_SUM_SAMPLES] += 1.0
            if sums[_SUM_UPDATES] < self._average_samples:
                discrete_state.set_value(self._sums_index, sums)
            else:
                self._finish_pose(context, discrete_state, seq.copy(), sums, t)
            return EventStatus.Succeeded()
        if phase == PHASE_START:
            lengths = self._geometry.lengths_from_readings(self._lengths_port.Eval(context))
            fk = forward_kinematics(self._geometry, lengths)
            if fk.status not in _SOLVED:
                return EventStatus.DidNothing()
            seq = seq.copy()
            seq[_SEQ_POSE] = 0
            discrete_state.set_value(self._setpoint_index, fk.pose)
            self._set_command(context, discrete_state, self._lengths(fk.pose))
            self._begin_move(discrete_state, seq, t, fk.pose, self._poses[0], PHASE_MOVE)
            discrete_state.set_value(self._seq_index, seq)
            self._set_progress(discrete_state, seq)
            return EventStatus.Succeeded()
        # PHASE_MOVE or PHASE_RETURN.
        move = context.get_discrete_state(self._move_index).get_value()
        q_from, q_to = move[0:6], move[6:12]
        elapsed = t - seq[_SEQ_T0]
        duration = seq[_SEQ_DURATION]
        if elapsed < duration - self._half_period:
            u = elapsed / duration if elapsed > 0 else 0.0
            s = u * u * u * (10.0 + u * (-15.0 + 6.0 * u))  # calibration_poses.minimum_jerk
            q = q_from + s * (q_to - q_from)
            discrete_state.set_value(self._setpoint_index, q)
            self._set_command(context, discrete_state, self._lengths(q))
            return EventStatus.Succeeded()
        # Arrived.
        discrete_state.set_value(self._setpoint_index, q_to)
        self._set_command(context, discrete_state, self._lengths(q_to))
        seq = seq.copy()
        if phase == PHASE_RETURN:
            seq[_SEQ_PHASE] = PHASE_DONE
            discrete_state.set_value(self._active_index, [0.0])
            if self._has_reference:
                discrete_state.set_value(self._offset_index, np.zeros(6))
        else:
            seq[_SEQ_PHASE] = PHASE_SETTLE
            # SETTLE ends at this time (it counts ``settle_samples`` updates from the next one).
            seq[_SEQ_T0] = t + self._settle_samples * self._config.period
        discrete_state.set_value(self._seq_index, seq)
        self._set_progress(discrete_state, seq)
        return EventStatus.Succeeded()
