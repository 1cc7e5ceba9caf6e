"""What a run writes for offline processing: its limb log and its loop log, in ``spft estimate``'s formats.

- ``limb_log.csv``: every sensor sample as the encoders and load cells read
  it (``t, l1..l6, f1..f6``), with ``phase`` (the calibration run's phase:
  start, move, settle, average, return; ``align`` after it) and ``pose_id``
  (the calibration pose, 1..n, on exactly the samples the calibration run
  averaged; empty elsewhere). ``spft calibrate limb_log.csv --gravity-model M``
  repeats the in-loop identification from it; ``spft estimate limb_log.csv
  --calibration calibration.yaml`` the in-loop estimate.
- ``loop_log.csv``: what the loop computed, every log period, as an
  estimate: ``t``, the FK pose ``x..gamma``, the gravity-compensated wrench
  ``Fx..Mz`` (what ``spft estimate`` computes), ``status``; then
  ``dynamic_Fx..dynamic_Mz`` (after the dynamic compensation: what the
  intention reads) and the controller's ``setpoint_x..setpoint_gamma``.

The estimator's outputs describe the sample FK last solved: the loop's row
at ``t`` is the offline estimate of the limb log's row at ``t - lag``, with
``lag = forward_kinematics.log_lag()`` (1 ms in ``diagrams/alignment.yaml``,
where FK solves every 5 ms, 1 ms before each row, as it was with a 1 kHz
solve).
"""

from pathlib import Path

from spft_drake.core.kinematics import FkStatus
from spft_drake.logio import TIME_COLUMN, TableWriter, write_log
from spft_drake.logs import POSE_COLUMNS, STATUS_COLUMN, WRENCH_COLUMNS
from spft_drake.systems.calibration_run import (
    CALIBRATION_PROGRESS_PHASE,
    CALIBRATION_PROGRESS_POSE,
    PHASE_AVERAGE,
    PHASE_DONE,
    PHASE_NAMES,
)
from spft_drake.systems.forward_kinematics import FK_STATUS_CODE, FK_STATUS_FROM_CODE

#: ``phase`` of the samples after the calibration run (or of all, without one).
ALIGN_PHASE = "align"


def limb_log_columns(diagram, context) -> dict:
    """The limb log's columns from the ``limb_log_*`` loggers of an alignment diagram."""
    lengths = diagram.GetSubsystemByName("limb_log_lengths").FindLog(context)
    forces = diagram.GetSubsystemByName("limb_log_forces").FindLog(context)
    t = lengths.sample_times().copy()
    n = t.size
    phase = [ALIGN_PHASE] * n
    pose_id = [""] * n
    if diagram.HasSubsystemNamed("limb_log_calibration"):
        progress = diagram.GetSubsystemByName("limb_log_calibration").FindLog(context).data().T
        for k, (code, pose) in enumerate(
            zip(progress[:, CALIBRATION_PROGRESS_PHASE], progress[:, CALIBRATION_PROGRESS_POSE], strict=True)
        ):
            code = int(code)
            # The calibration run reads the sample shown at t in its update at t, in the phase shown at t.
            if code != PHASE_DONE:
                phase[k] = PHASE_NAMES[code]
            if code == PHASE_AVERAGE:
                pose_id[k] = str(int(pose) + 1)
    return {
        TIME_COLUMN: t,
        "lengths": lengths.data().T.copy(),
        "forces": forces.data().T.copy(),
        "phase": phase,
        "pose_id": pose_id,
    }


def write_limb_log(path: Path, columns: dict) -> Path:
    """Write ``limb_log_columns`` as a limb log (CSV or Parquet by the name), atomically."""
    write_log(
        path,
        columns[TIME_COLUMN],
        columns["lengths"],
        columns["forces"],
        {"phase": columns["phase"], "pose_id": columns["pose_id"]},
    )
    return path


def write_loop_log(path: Path, logs: dict) -> Path:
    """Write the loop's own estimates (from ``simulate``'s logs) in the estimate format, plus its extras."""
    t, pose = logs["pose_estimated"]
    _, static = logs["wrench_gravity_compensated"]
    _, dynamic = logs["wrench_estimated"]
    _, fk_status = logs["fk_status"]
    _, setpoint = logs["pose_setpoint"]
    codes = fk_status[:, FK_STATUS_CODE].astype(int)
    status = [FK_STATUS_FROM_CODE.get(c, FkStatus.NONFINITE).value for c in codes]
    columns = {TIME_COLUMN: t}
    columns.update({name: pose[:, k] for k, name in enumerate(POSE_COLUMNS)})
    columns.update({name: static[:, k] for k, name in enumerate(WRENCH_COLUMNS)})
    columns[STATUS_COLUMN] = status
    columns.update({f"dynamic_{name}": dynamic[:, k] for k, name in enumerate(WRENCH_COLUMNS)})
    columns.update({f"setpoint_{name}": setpoint[:, k] for k, name in enumerate(POSE_COLUMNS)})
    with TableWriter(path) as w:
        w.write(columns)
    return path


def write_session_log(path: Path, logs: dict) -> Path:
    """Write an interactive session's log: what the person did and what the platform did, every log period.

    Columns: ``t``; the push at the handle ``push_Fx..push_Mz`` (N, N·m, in P);
    ``stop_request`` (the stop button, 0/1); ``protective_stop`` and
    ``moving`` (the controller's status, 0/1); the intention's ``motion``
    (0 idle, 1 translate, 2 rotate); the true pose ``x..gamma`` and the
    set-point ``setpoint_x..setpoint_gamma``. Every logger runs at the same
    period from t = 0, so the rows line up.
    """
    from spft_drake.systems.alignment_controller import CONTROLLER_STATUS_MOVING, CONTROLLER_STATUS_PROTECTIVE_STOP
    from spft_drake.systems.intention_recognition import INTENTION_MOTION

    t, push = logs["operator_push"]
    n = t.size

    def rows(name):
        return logs[name][1][:n]

    status = rows("controller_status")
    columns = {TIME_COLUMN: t}
    columns.update({f"push_{name}": push[:, k] for k, name in enumerate(WRENCH_COLUMNS)})
    columns["stop_request"] = rows("stop_request")[:, 0]
    columns["protective_stop"] = status[:, CONTROLLER_STATUS_PROTECTIVE_STOP]
    columns["moving"] = status[:, CONTROLLER_STATUS_MOVING]
    columns["motion"] = rows("intention")[:, INTENTION_MOTION]
    columns.update({name: rows("pose_true")[:, k] for k, name in enumerate(POSE_COLUMNS)})
    columns.update({f"setpoint_{name}": rows("pose_setpoint")[:, k] for k, name in enumerate(POSE_COLUMNS)})
    with TableWriter(path) as w:
        w.write(columns)
    return path
