"""The offline chain on logs: limb logs in, pose + wrench estimates out; calibration from logs.

A *limb log* (``spft_drake.logio``: CSV, Parquet or an LCM log) names at
least ``t, l1..l6, f1..f6``: time (s), limb lengths joint centre to joint
centre (m) and axial limb forces (N, tension positive); other columns are
carried through. An *estimate* is what ``spft estimate`` writes: ``t``, the
pose ``x, y, z, alpha, beta, gamma`` (m, rad), the wrench ``Fx..Mz`` (N, N·m,
at o1 in P), a ``status`` column holding the FkStatus value, then the log's
other columns (one named like an estimate column is written as ``log_NAME``).
Floats are written in their shortest exact form, so reading back gives the
same doubles; a failed row has empty pose and wrench cells.

Both commands stream the log in chunks (``logio.iter_log``): memory is
bounded by the chunk, whatever the length of the log. Data rows are numbered
from 1, header excluded, as in ``SpftInputError``.
"""

from __future__ import annotations

import csv
import io
import math
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

from spft_drake.core.chain import estimate_batch
from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.gravity import GravityIdentification, GravityModel, identify_gravity
from spft_drake.core.kinematics import FkStatus
from spft_drake.errors import SpftInputError
from spft_drake.logio import (
    FORCE_COLUMNS,
    LENGTH_COLUMNS,
    LOG_COLUMNS,
    TIME_COLUMN,
    LimbLog,
    Table,
    TableWriter,
    csv_text,
    iter_log,
    log_format,
    prefetch,
    progress_bar,
    read_log,
    read_table,
)
from spft_drake.rosbag import (
    ESTIMATE_POSE_TOPIC,
    ESTIMATE_STATUS_TOPIC,
    ESTIMATE_WRENCH_TOPIC,
    BagWriter,
    is_bag,
    topic_messages,
)

__all__ = [
    "DEFAULT_GROUP_TOLERANCE",
    "ESTIMATE_COLUMNS",
    "FORCE_COLUMNS",
    "LENGTH_COLUMNS",
    "LOG_COLUMNS",
    "POSE_COLUMNS",
    "POSE_ID_COLUMNS",
    "STATUS_COLUMN",
    "TIME_COLUMN",
    "WRENCH_COLUMNS",
    "LimbLog",
    "calibrate_log",
    "estimate_file",
    "estimate_log",
    "format_estimate_csv",
    "format_log_csv",
    "read_estimate_wrenches",
    "read_log",
    "read_table",
]

POSE_COLUMNS = ("x", "y", "z", "alpha", "beta", "gamma")
WRENCH_COLUMNS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
STATUS_COLUMN = "status"
ESTIMATE_COLUMNS = (TIME_COLUMN, *POSE_COLUMNS, *WRENCH_COLUMNS, STATUS_COLUMN)
#: Prefix of a log's extra column whose name is an estimate column's.
CLASH_PREFIX = "log_"
#: Columns that label the static poses of a calibration log, in order of preference.
POSE_ID_COLUMNS = ("pose_id", "pose")

#: Default pose-grouping tolerance of ``calibrate_log``: 0.1 mm and 0.01 deg
#: (about twice the paper's 0.05 mm resolution, and its angular equivalent
#: over the ~0.9 m joint spacing).
DEFAULT_GROUP_TOLERANCE = (1e-4, math.radians(0.01))

_SOLVED = (FkStatus.OK, FkStatus.OUTSIDE_WORKSPACE)
_status_text = np.frompyfunc(lambda s: s.value, 1, 1)  # FkStatus object array -> its values


def format_log_csv(t, lengths, forces, extra: dict[str, list] | None = None) -> str:
    """A limb log as CSV text (synthetic logs in tests and examples), floats exact."""
    header = list(LOG_COLUMNS) + list(extra or {})
    cols = [np.asarray(t, dtype=float)[:, None], np.asarray(lengths, dtype=float), np.asarray(forces, dtype=float)]
    numbers = np.hstack(cols).tolist()
    extras = list(zip(*(extra or {}).values(), strict=True)) if extra else [()] * len(numbers)
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(header)
    for values, more in zip(numbers, extras, strict=True):
        w.writerow(["" if v != v else repr(v) for v in values] + [str(m) for m in more])
    return out.getvalue()


# --------------------------------------------------------------------------- estimate


@dataclass(frozen=True)
class LogEstimate:
    """The chain's output for every row of a limb log.

    Attributes:
        log: The input log.
        poses: (n, 6); NaN where FK failed.
        wrenches: (n, 6) [F; M] at o1 in P, compensated if ``compensated``;
            NaN where FK failed or a force was missing.
        status: (n,) object array of FkStatus.
        compensated: Whether a gravity model was subtracted.
    """

    log: LimbLog
    poses: np.ndarray
    wrenches: np.ndarray
    status: np.ndarray
    compensated: bool

    def status_counts(self) -> dict[str, int]:
        """Rows per status value, in FkStatus order, zero counts omitted."""
        return _ordered_counts(Counter(s.value for s in self.status))

    def summary_line(self) -> str:
        """One line: rows, how many are ok, failures by status, compensation."""
        return _summary_line(self.status_counts(), self.compensated)


def _ordered_counts(counts) -> dict[str, int]:
    return {s.value: counts[s.value] for s in FkStatus if counts[s.value]}


def _summary_line(counts: dict[str, int], compensated: bool) -> str:
    counts = dict(counts)
    n = sum(counts.values())
    n_ok = counts.pop(FkStatus.OK.value, 0)
    failed = ", ".join(f"{k} {v}" for k, v in counts.items()) or "none"
    comp = "gravity-compensated" if compensated else "not compensated (raw G f)"
    return f"{n} rows: {n_ok} ok; not ok: {failed}; {comp}"


def estimate_log(geometry: PlatformGeometry, log: LimbLog, gravity: GravityModel | None = None) -> LogEstimate:
    """FK + G f (+ compensation) for every row of a log.

    A row with a NaN/inf length gets status ``nonfinite`` from FK. A row whose
    lengths are fine but a force is not keeps its pose and gets status
    ``nonfinite`` with an empty wrench: its pose is still a valid measurement.
    """
    bad_force = ~np.all(np.isfinite(log.forces), axis=1)
    # Zeros instead of the non-finite forces keep inf * 0 from warning; those
    # rows' wrenches are blanked below.
    forces = np.where(bad_force[:, None], 0.0, log.forces)
    result = estimate_batch(geometry, log.lengths, forces, gravity)
    status = result.status.copy()
    wrenches = result.wrenches.copy()
    status[bad_force] = FkStatus.NONFINITE
    wrenches[bad_force] = np.nan
    return LogEstimate(log=log, poses=result.poses, wrenches=wrenches, status=status, compensated=gravity is not None)


def output_name(name: str, log: LimbLog) -> str:
    """The name an extra column of ``log`` gets in an estimate: its own, or ``log_NAME`` if it clashes."""
    if name not in ESTIMATE_COLUMNS:
        return name
    renamed = CLASH_PREFIX + name
    if renamed in log.extra:
        raise SpftInputError(
            f"this column name is one that 'spft estimate' writes, and {renamed!r} is taken too; rename it in the log",
            path=log.path,
            field=name,
        )
    return renamed


def estimate_columns(est: LogEstimate) -> dict:
    """The estimate as columns for ``logio.TableWriter``: t, pose, wrench, status, the log's other columns."""
    columns = {TIME_COLUMN: est.log.t}
    for k, name in enumerate(POSE_COLUMNS):
        columns[name] = est.poses[:, k]
    for k, name in enumerate(WRENCH_COLUMNS):
        columns[name] = est.wrenches[:, k]
    columns[STATUS_COLUMN] = pa.array(_status_text(est.status), type=pa.string())
    for name, values in est.log.extra.items():
        columns[output_name(name, est.log)] = values
    return columns


def format_estimate_csv(est: LogEstimate) -> str:
    """The estimate as CSV text, as ``spft estimate`` writes it (for small logs and tests)."""
    return csv_text(estimate_columns(est))


@dataclass(frozen=True)
class EstimateRun:
    """What ``estimate_file`` did: rows per status and whether it compensated."""

    path: str
    status_counts: dict[str, int]
    compensated: bool
    renamed: dict[str, str]

    def summary_line(self) -> str:
        return _summary_line(self.status_counts, self.compensated)


def estimate_file(
    geometry: PlatformGeometry,
    path,
    output,
    gravity: GravityModel | None = None,
    *,
    fmt: str | None = None,
    channel: str | None = None,
    topic: str | None = None,
    output_format: str | None = None,
    chunk_rows: int | None = None,
    progress: bool = True,
) -> EstimateRun:
    """``spft estimate``: FK + G f (+ compensation) for every row of a log, streamed to ``output``.

    Args:
        geometry: The platform.
        path: The log (CSV, Parquet or LCM; ``fmt`` or its name says which).
        output: The estimate file (CSV, or Parquet by its name); None: CSV on stdout.
        gravity: Compensate with this model; None: the raw G f.
        fmt: The log's format; None: from its name.
        channel: The status channel of an LCM log.
        topic: The JointState topic of a ROS 2 bag.
        output_format: "csv" or "parquet"; None: from the output's name (an
            ``.mcap`` output is a ROS 2 bag: ``EstimateBagWriter``).
        chunk_rows: Rows per chunk (default ``logio.CHUNK_ROWS``).
        progress: Show a progress bar on stderr when it is a terminal.

    The output appears whole or not at all: it is written to a temporary file
    and renamed into place (stdout: copied out) only once every row is done.
    """
    kind = log_format(path, fmt)
    options = {} if chunk_rows is None else {"chunk_rows": chunk_rows}
    counts: Counter = Counter()
    renamed: dict[str, str] = {}
    bar = progress_bar(path, kind, "spft estimate") if progress else None
    # Three stages on their own threads: pyarrow reads ahead and writes behind (both without the
    # GIL) while the chain runs on this one.
    writing = None
    try:
        sink = EstimateBagWriter(output) if is_bag_output(output) else TableWriter(output, output_format)
        log = iter_log(path, fmt=kind, allow_nonfinite=True, channel=channel, topic=topic, **options)
        with sink as writer, ThreadPoolExecutor(1) as behind:
            for chunk in prefetch(log):
                est = estimate_log(geometry, chunk, gravity)
                columns = estimate_columns(est)
                if writing is None:  # the first chunk: every chunk has the same columns
                    names = {n: output_name(n, chunk) for n in chunk.extra}
                    renamed = {n: out for n, out in names.items() if out != n}
                if writing is not None:
                    writing.result()
                writing = behind.submit(writer.write, columns)
                for item in columns[STATUS_COLUMN].value_counts().to_pylist():
                    counts[item["values"]] += item["counts"]
                if bar is not None:
                    bar.update(len(chunk))
            if writing is not None:
                writing.result()
    finally:
        if bar is not None:
            bar.close()
    return EstimateRun(str(path), _ordered_counts(counts), gravity is not None, renamed)


def is_bag_output(path) -> bool:
    """An output named ``*.mcap`` is a ROS 2 bag."""
    return path is not None and Path(path).suffix.lower() == ".mcap"


#: DiagnosticStatus level of each FK status on ``ESTIMATE_STATUS_TOPIC``: ok OK, outside the box WARN, else ERROR.
_STATUS_LEVEL = {FkStatus.OK.value: 0, FkStatus.OUTSIDE_WORKSPACE.value: 1}
#: The status's name in the DiagnosticArray of ``ESTIMATE_STATUS_TOPIC``.
FK_DIAGNOSTIC = "spft/forward_kinematics"


class EstimateBagWriter:
    """``estimate_columns`` chunks as a ROS 2 bag (one MCAP file), one message per row on each topic.

    ``ESTIMATE_WRENCH_TOPIC``: WrenchStamped, the wrench at o1 in P (frame
    ``platform``); ``ESTIMATE_POSE_TOPIC``: PoseStamped, P in B (frame
    ``base``); ``ESTIMATE_STATUS_TOPIC``: DiagnosticArray whose status
    ``spft/forward_kinematics`` has the row's status as its message. A row
    with no pose or wrench has NaN there. The log's other columns are not
    written. Whole or not at all, as ``TableWriter``.
    """

    def __init__(self, path):
        self._bag = BagWriter(path)

    def write(self, columns: dict) -> None:
        t = columns[TIME_COLUMN]
        status = columns[STATUS_COLUMN].to_pylist()
        self._bag.wrenches(ESTIMATE_WRENCH_TOPIC, t, np.column_stack([columns[c] for c in WRENCH_COLUMNS]))
        self._bag.poses(ESTIMATE_POSE_TOPIC, t, np.column_stack([columns[c] for c in POSE_COLUMNS]))
        levels = [_STATUS_LEVEL.get(s, 2) for s in status]
        self._bag.diagnostics(ESTIMATE_STATUS_TOPIC, t, FK_DIAGNOSTIC, levels, status, {})
        self._bag.flush()

    def __enter__(self):
        return self

    def __exit__(self, kind, value, tb):
        return self._bag.__exit__(kind, value, tb)


@dataclass(frozen=True)
class EstimateWrenches:
    """The ok rows of an estimate file.

    Attributes:
        path: The file.
        wrenches: (n_ok, 6) wrenches of the rows whose status is ok.
        status_counts: Rows per status value in the file.
    """

    path: str
    wrenches: np.ndarray
    status_counts: dict[str, int]


def read_estimate_wrenches(path: Path | str, where: tuple[str, str] | None = None) -> EstimateWrenches:
    """Read the wrenches of the ``status == ok`` rows of an ``spft estimate`` output (CSV or Parquet).

    Args:
        path: The estimate.
        where: (column, text): only the rows whose cell in that column reads
            ``text`` (whitespace around it ignored), e.g. ("set", "1").

    Raises:
        SpftInputError: a column is missing, a status is unknown, or an ok
            row's wrench cell is not a finite number.
    """
    what = "an 'spft estimate' output with columns Fx..Mz and status"
    wanted = (*WRENCH_COLUMNS, STATUS_COLUMN)
    if is_bag(path):
        if where is not None:
            raise SpftInputError("--where selects rows of a table; not with a bag", path=path, field="--where")
        return read_bag_estimate_wrenches(path)
    if where is not None:
        return _select(_estimate_table(path, (*wanted, where[0]), what), where, what)
    if log_format(path) == "parquet":
        try:
            table = pq.read_table(path, columns=list(wanted))
        except (OSError, pa.ArrowException, ValueError) as e:
            raise SpftInputError(f"cannot read {what} ({' '.join(str(e).split())})", path=path)
        result = _estimate_wrenches(str(path), table)
        if result is None:  # name the first bad row
            return _estimate_wrenches_plain(_parquet_as_text(str(path), table), what)
        return result
    try:
        table = pacsv.read_csv(
            path,
            parse_options=pacsv.ParseOptions(ignore_empty_lines=False),
            convert_options=pacsv.ConvertOptions(
                include_columns=list(wanted),
                column_types={**{c: pa.float64() for c in WRENCH_COLUMNS}, STATUS_COLUMN: pa.string()},
                null_values=[""],
                strings_can_be_null=False,
            ),
        )
        result = _estimate_wrenches(str(path), table)
    except (pa.ArrowException, OSError, UnicodeDecodeError):
        result = None
    if result is not None:
        return result
    # The plain reader names the file, row and field of whatever the fast one could not take.
    return _estimate_wrenches_plain(read_table(path, wanted, what=what), what)


def read_bag_estimate_wrenches(path) -> EstimateWrenches:
    """The ok rows' wrenches of an ``spft estimate -o OUT.mcap`` bag: the status and wrench topics, row by row."""
    status = []
    for k, _, msg in topic_messages(path, ESTIMATE_STATUS_TOPIC, ("diagnostic_msgs/msg/DiagnosticArray",)):
        texts = [s.message.strip() for s in msg.status if s.name == FK_DIAGNOSTIC]
        if len(texts) != 1 or texts[0] not in _STATUS_VALUES:
            raise SpftInputError(
                f"topic {ESTIMATE_STATUS_TOPIC!r}, message {k}: no {FK_DIAGNOSTIC} status of"
                f" {', '.join(s.value for s in FkStatus)}",
                path=path,
            )
        status.append(texts[0])
    ok, wrenches, n_wrenches = [s == FkStatus.OK.value for s in status], [], 0
    for k, _, msg in topic_messages(path, ESTIMATE_WRENCH_TOPIC, ("geometry_msgs/msg/WrenchStamped",)):
        if k <= len(ok) and ok[k - 1]:
            f, m = msg.wrench.force, msg.wrench.torque
            w = [f.x, f.y, f.z, m.x, m.y, m.z]
            if not all(math.isfinite(v) for v in w):
                raise SpftInputError(f"topic {ESTIMATE_WRENCH_TOPIC!r}, message {k}: an ok row's wrench {w}", path=path)
            wrenches.append(w)
        n_wrenches = k
    if status and n_wrenches != len(status):
        raise SpftInputError(
            f"{n_wrenches} messages on {ESTIMATE_WRENCH_TOPIC!r}, {len(status)} on {ESTIMATE_STATUS_TOPIC!r};"
            " expected one of each per row",
            path=path,
        )
    W = np.array(wrenches, dtype=float).reshape(-1, 6)
    return EstimateWrenches(path=str(path), wrenches=W, status_counts=_ordered_counts(Counter(status)))


def log_ok_wrenches(geometry: PlatformGeometry, chunks, gravity: GravityModel | None = None) -> EstimateWrenches:
    """``read_estimate_wrenches`` of a limb log's estimate, computed chunk by chunk, not written."""
    counts: Counter = Counter()
    ok, path = [], ""
    for chunk in chunks:
        est = estimate_log(geometry, chunk, gravity)
        path = chunk.path
        counts.update(s.value for s in est.status)
        ok.append(est.wrenches[np.array([s is FkStatus.OK for s in est.status], dtype=bool)])
    W = np.vstack(ok) if ok else np.empty((0, 6))
    return EstimateWrenches(path=path, wrenches=W, status_counts=_ordered_counts(counts))


def _estimate_table(path, wanted, what: str):
    """The plain text table of an estimate's columns ``wanted`` (CSV or Parquet)."""
    if log_format(path) == "parquet":
        try:
            return _parquet_as_text(str(path), pq.read_table(path, columns=list(wanted)))
        except (OSError, pa.ArrowException, ValueError) as e:
            raise SpftInputError(f"cannot read {what} ({' '.join(str(e).split())})", path=path)
    return read_table(path, wanted, what=what)


def _select(table, where: tuple[str, str], what: str) -> EstimateWrenches:
    column, value = where
    k = table.columns.index(column)
    keep = [j for j, r in enumerate(table.records) if r[k].strip() == value.strip()]
    if not keep:
        raise SpftInputError(f"no row reads {value!r}", path=table.path, field=column)
    sub = Table(table.path, table.columns, [table.records[j] for j in keep], [table.rows[j] for j in keep])
    return _estimate_wrenches_plain(sub, what)


def _estimate_wrenches(path: str, table) -> EstimateWrenches | None:
    """The fast path over typed columns; None when something needs naming (the plain path does that)."""
    status = table.column(STATUS_COLUMN).to_pylist()
    counts = Counter(s.strip() if isinstance(s, str) else s for s in status)
    if any(s not in _STATUS_VALUES for s in counts):
        return None
    ok = np.array([isinstance(s, str) and s.strip() == FkStatus.OK.value for s in status], dtype=bool)
    W = np.column_stack([table.column(c).to_numpy(zero_copy_only=False) for c in WRENCH_COLUMNS])
    W = W[ok] if W.size else np.empty((0, 6))
    if not np.all(np.isfinite(W)):
        return None
    return EstimateWrenches(path=path, wrenches=W.reshape(-1, 6), status_counts=_ordered_counts(counts))


_STATUS_VALUES = {s.value for s in FkStatus}


def _parquet_as_text(path: str, table):
    names = table.column_names
    cells = [
        ["" if v is None else (v if isinstance(v, str) else repr(float(v))) for v in table.column(c).to_pylist()]
        for c in names
    ]
    records = [list(r) for r in zip(*cells, strict=True)]
    return Table(path=path, columns=tuple(names), records=records, rows=list(range(1, len(records) + 1)))


def _estimate_wrenches_plain(table, what: str) -> EstimateWrenches:
    statuses = []
    for cell, row in zip(table.cells(STATUS_COLUMN), table.rows, strict=True):
        s = cell.strip()
        if s not in _STATUS_VALUES:
            raise SpftInputError(
                f"unknown status {s!r}; accepted: {', '.join(s.value for s in FkStatus)}",
                path=table.path,
                row=row,
                field=STATUS_COLUMN,
            )
        statuses.append(s)
    ok = [j for j, s in enumerate(statuses) if s == FkStatus.OK.value]
    if ok:
        W = np.column_stack([table.numbers(c, select=ok) for c in WRENCH_COLUMNS])
    else:
        W = np.empty((0, 6))
    return EstimateWrenches(path=table.path, wrenches=W, status_counts=_ordered_counts(Counter(statuses)))


# --------------------------------------------------------------------------- calibrate


def group_by_label(labels) -> np.ndarray:
    """Group index per row from a label column (same text, same pose), first-seen order."""
    index: dict[str, int] = {}
    return np.array([index.setdefault(s.strip(), len(index)) for s in labels], dtype=int)


def group_consecutive_poses(poses, translation_tolerance: float, rotation_tolerance: float) -> np.ndarray:
    """Group index per row: consecutive rows whose poses agree with the group's first row.

    Comparing with the first row of the group, not the previous row, keeps a
    slow motion from chaining into one group: every member lies within the
    tolerance of the group's first pose.

    Args:
        poses: (n, 6) poses, all finite.
        translation_tolerance: Largest |dx|, |dy|, |dz| within a group, m.
        rotation_tolerance: Largest |d alpha|, |d beta|, |d gamma| within a group, rad.
    """
    grouper = _ConsecutivePoses(translation_tolerance, rotation_tolerance)
    return np.array(grouper.labels(np.asarray(poses, dtype=float)), dtype=int)


class _ConsecutivePoses:
    """``group_consecutive_poses`` over a log that comes in chunks: the anchor carries over."""

    def __init__(self, translation_tolerance: float, rotation_tolerance: float):
        self._dt, self._dr = translation_tolerance, rotation_tolerance
        self._anchor = None
        self._group = -1

    def labels(self, poses) -> list[int]:
        labels = []
        for q in poses:
            d = None if self._anchor is None else np.abs(q - self._anchor)
            if d is None or d[:3].max() > self._dt or d[3:].max() > self._dr:
                self._group += 1
                self._anchor = q
            labels.append(self._group)
        return labels


@dataclass(frozen=True)
class LogCalibration:
    """A gravity identification from a log, and how its rows were grouped.

    Attributes:
        identification: The identified model and its standard errors.
        grouping: How rows were grouped into poses, in words.
        n_rows: Rows in the log.
        rows_per_pose: Rows averaged for each pose used, (n_poses,).
        poses: FK pose of each group's mean lengths, (n_poses, 6).
        wrenches: G f of each group's mean forces at that pose, (n_poses, 6).
        dropped_groups: Groups left out for having too few rows.
    """

    identification: GravityIdentification
    grouping: str
    n_rows: int
    rows_per_pose: np.ndarray
    poses: np.ndarray
    wrenches: np.ndarray
    dropped_groups: int

    def summary_lines(self) -> list[str]:
        sizes = self.rows_per_pose
        lines = [
            f"{self.n_rows} rows -> {sizes.size} poses ({self.grouping}); rows per pose {sizes.min()}..{sizes.max()}"
        ]
        if self.dropped_groups:
            lines.append(f"  {self.dropped_groups} groups dropped for having too few rows")
        return lines + self.identification.summary_lines()


def calibrate_log(
    geometry: PlatformGeometry,
    log,
    *,
    group_tolerance: tuple[float, float] = DEFAULT_GROUP_TOLERANCE,
    min_rows_per_pose: int = 1,
    gravity_model: str = "paper",
) -> LogCalibration:
    """Identify the gravity model from an unloaded log.

    Rows are grouped into static poses: by the ``pose_id`` (else ``pose``)
    column when there is one (rows with an empty label are transit or other
    rows and are left out), else by consecutive rows whose FK poses agree
    within ``group_tolerance``. Each group's lengths and forces are averaged
    and FK + G f is taken of the means: G is linear in f, and over a group
    spread below the tolerance FK of the mean lengths differs from the mean
    of per-row poses only to second order, so this is the paper's average of
    the readings at each pose.

    Args:
        geometry: The platform.
        log: An unloaded log read strictly (every cell finite): a LimbLog,
            or the chunks of one (``logio.iter_log``), summed as they come.
        group_tolerance: (m, rad) tolerance of the consecutive grouping.
        min_rows_per_pose: Groups with fewer rows are dropped (transit rows
            between static poses form small groups).
        gravity_model: "paper" or "extended" (``core.gravity.MODEL_KINDS``).

    Raises:
        SpftInputError: lengths no pose can produce (naming the row), fewer
            than 3 poses, or poses that do not determine the model.
    """
    chunks = [log] if isinstance(log, LimbLog) else log
    groups = _PoseGroups(group_tolerance)
    path = ""
    for chunk in chunks:
        path = chunk.path
        groups.add(geometry, chunk)
    if groups.n_rows == 0:
        raise SpftInputError("no rows to calibrate from", path=path)
    keys = list(groups.sums)
    sums = np.array([groups.sums[k] for k in keys]).reshape(-1, 13)
    sizes = sums[:, 12].astype(int)
    keep = np.flatnonzero(sizes >= min_rows_per_pose)
    grouping = groups.grouping
    if keep.size < 3:
        raise SpftInputError(
            f"found {keep.size} poses ({grouping}, at least {min_rows_per_pose} rows each);"
            " the gravity model needs at least 3 poses with different tilts",
            path=path,
        )
    mean_lengths = sums[keep, 0:6] / sizes[keep, None]
    mean_forces = sums[keep, 6:12] / sizes[keep, None]
    means = estimate_batch(geometry, mean_lengths, mean_forces)
    for k, s in enumerate(means.status):
        if s not in _SOLVED:
            first = groups.first_rows[keys[keep[k]]]
            raise SpftInputError(
                f"the mean lengths of the pose starting at row {first} have no FK solution ({s.value});"
                " do its rows belong to one pose?",
                path=path,
            )
    try:
        ident = identify_gravity(means.poses, means.wrenches, model=gravity_model, geometry=geometry)
    except ValueError as e:
        raise SpftInputError(f"cannot identify the gravity model: {e}", path=path)
    return LogCalibration(
        identification=ident,
        grouping=grouping,
        n_rows=groups.n_rows,
        rows_per_pose=sizes[keep],
        poses=means.poses,
        wrenches=means.wrenches,
        dropped_groups=int(len(keys) - keep.size),
    )


class _PoseGroups:
    """Per-pose sums of lengths and forces, gathered chunk by chunk (``calibrate_log``)."""

    def __init__(self, group_tolerance):
        self.tolerance = group_tolerance
        self.sums: dict = {}  # group key -> [sum l (6), sum f (6), rows]
        self.first_rows: dict = {}
        self.n_rows = 0
        self.skipped = 0
        self.grouping = ""
        self._id_column = None
        self._consecutive = _ConsecutivePoses(*group_tolerance)

    def add(self, geometry: PlatformGeometry, log: LimbLog) -> None:
        if self.n_rows == 0:
            self._id_column = next((c for c in POSE_ID_COLUMNS if c in log.extra), None)
            dt, dr = self.tolerance
            self.grouping = (
                f"grouped by column '{self._id_column}'"
                if self._id_column is not None
                else f"consecutive rows within {dt * 1e3:g} mm and {math.degrees(dr):g} deg"
            )
        self.n_rows += len(log)
        if np.any(log.nonfinite):
            # A strict read never gets here; a caller building a LimbLog by hand might.
            row = int(log.rows[np.flatnonzero(log.nonfinite)[0]])
            raise SpftInputError("non-finite length or force; calibration needs every reading", path=log.path, row=row)
        per_row = estimate_batch(geometry, log.lengths, log.forces)
        _check_solved(geometry, log, per_row.status)
        if self._id_column is not None:
            values = log.extra[self._id_column]
            values = values.to_pylist() if hasattr(values, "to_pylist") else values
            labels = ["" if v is None else str(v).strip() for v in values]
        else:
            labels = self._consecutive.labels(per_row.poses)
        for j, label in enumerate(labels):
            if label == "":
                self.skipped += 1
                continue
            s = self.sums.get(label)
            if s is None:
                s = self.sums[label] = np.zeros(13)
                self.first_rows[label] = int(log.rows[j])
            s[0:6] += log.lengths[j]
            s[6:12] += log.forces[j]
            s[12] += 1.0


def _check_solved(geometry: PlatformGeometry, log: LimbLog, status) -> None:
    """Every row's lengths must have a pose (naming the first row that has none)."""
    for j, s in enumerate(status):
        if s in _SOLVED:
            continue
        row = int(log.rows[j])
        if s is FkStatus.STROKE:
            lo, hi = geometry.stroke.min_length, geometry.stroke.max_length
            i = int(np.flatnonzero((log.lengths[j] < lo) | (log.lengths[j] > hi))[0])
            raise SpftInputError(
                f"{float(log.lengths[j, i])!r} m is outside the stroke [{lo}, {hi}] m: no pose produces these lengths",
                path=log.path,
                row=row,
                field=LENGTH_COLUMNS[i],
            )
        raise SpftInputError(
            f"forward kinematics found no pose for these lengths ({s.value})", path=log.path, row=row, field="l1..l6"
        )
