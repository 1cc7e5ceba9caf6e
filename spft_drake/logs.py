"""CSV logs of the offline chain: limb logs in, pose + wrench estimates out.

A *limb log* is a CSV file with a header naming at least ``t, l1..l6, f1..f6``:
time (s), limb lengths joint centre to joint centre (m) and axial limb forces
(N, tension positive). Columns may come in any order, whitespace around names
and cells is ignored, and any other column is carried through to the outputs
as text. An *estimate* is what ``spft estimate`` writes: ``t``, the pose
``x, y, z, alpha, beta, gamma`` (m, rad), the wrench ``Fx..Mz`` (N, N·m, at o1
in P), a ``status`` column holding the FkStatus value, then the log's other
columns. Floats are written with ``repr`` (shortest exact form), so reading
back gives the same doubles; a failed row has empty pose and wrench cells.

Data rows are numbered from 1, header excluded, as in ``SpftInputError``.
"""

from __future__ import annotations

import csv
import io
import math
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from spft_drake.core.chain import estimate_batch
from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.gravity import GravityIdentification, GravityModel, identify_gravity
from spft_drake.core.kinematics import FkStatus
from spft_drake.errors import SpftInputError

TIME_COLUMN = "t"
LENGTH_COLUMNS = tuple(f"l{i}" for i in range(1, 7))
FORCE_COLUMNS = tuple(f"f{i}" for i in range(1, 7))
LOG_COLUMNS = (TIME_COLUMN, *LENGTH_COLUMNS, *FORCE_COLUMNS)
POSE_COLUMNS = ("x", "y", "z", "alpha", "beta", "gamma")
WRENCH_COLUMNS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
STATUS_COLUMN = "status"
ESTIMATE_COLUMNS = (TIME_COLUMN, *POSE_COLUMNS, *WRENCH_COLUMNS, STATUS_COLUMN)
#: Columns that label the static poses of a calibration log, in order of preference.
POSE_ID_COLUMNS = ("pose_id", "pose")

#: Default pose-grouping tolerance of ``calibrate_log``: 0.1 mm and 0.01 deg
#: (about twice the paper's 0.05 mm resolution, and its angular equivalent
#: over the ~0.9 m joint spacing).
DEFAULT_GROUP_TOLERANCE = (1e-4, math.radians(0.01))

_SOLVED = (FkStatus.OK, FkStatus.OUTSIDE_WORKSPACE)


# --------------------------------------------------------------------------- reading


@dataclass(frozen=True)
class Table:
    """A CSV file as text: its stripped column names and its data records.

    Attributes:
        path: The file.
        columns: Column names, whitespace stripped, in file order.
        records: One list of cells per data row (all the header's length).
        rows: The 1-based data row number of each record (blank lines are
            skipped but counted, so row N is line N + 1 of a plain file).
    """

    path: str
    columns: tuple[str, ...]
    records: list[list[str]]
    rows: list[int]

    def cells(self, name: str) -> list[str]:
        """The cells of one column, as read."""
        k = self.columns.index(name)
        return [r[k] for r in self.records]

    def numbers(self, name: str, *, allow_nonfinite: bool = False, select=None) -> np.ndarray:
        """One column as floats.

        Args:
            name: The column.
            allow_nonfinite: Read NaN, inf and empty cells as NaN/inf instead
                of raising (empty reads as NaN: a missing reading).
            select: Optional indices of the records to read (others are not
                looked at).

        Raises:
            SpftInputError: naming the file, row and column of the first cell
                that is not a (finite) number.
        """
        k = self.columns.index(name)
        idx = range(len(self.records)) if select is None else select
        raw = [self.records[j][k] for j in idx]
        try:
            # Fast path (float() ignores surrounding whitespace); on failure,
            # scan again to name the offending cell.
            values = np.array(list(map(float, raw)), dtype=float)
        except ValueError:
            values = None
        if values is not None and (allow_nonfinite or np.all(np.isfinite(values))):
            return values
        texts = [c.strip() for c in raw]
        if allow_nonfinite:
            try:
                # An empty cell is a missing reading.
                return np.array([math.nan if s == "" else float(s) for s in texts], dtype=float)
            except ValueError:
                pass
        for j, s in zip(idx, texts, strict=True):
            row = self.rows[j]
            if s == "" and allow_nonfinite:
                continue
            if s == "":
                raise SpftInputError("empty cell, expected a number", path=self.path, row=row, field=name)
            try:
                v = float(s)
            except ValueError:
                raise SpftInputError(f"{s!r} is not a number", path=self.path, row=row, field=name)
            if not allow_nonfinite and not math.isfinite(v):
                raise SpftInputError(f"{s!r} is not a finite number", path=self.path, row=row, field=name)
        raise AssertionError("unreachable: a bad cell was detected but not found")  # pragma: no cover


def read_table(path: Path | str, required, *, what: str = "a CSV file") -> Table:
    """Read a CSV file with a header; check that the required columns are there.

    Raises:
        SpftInputError: the file cannot be read, is empty, has no data rows, a
            required column is missing, a column name is empty or repeated, or
            a row has a different number of fields than the header.
    """
    path = Path(path)
    try:
        # utf-8-sig: spreadsheet programs often start a CSV with a byte-order mark.
        text = path.read_text(encoding="utf-8-sig")
    except OSError as e:
        raise SpftInputError(f"cannot read file: {e.strerror}", path=path)
    except UnicodeDecodeError as e:
        raise SpftInputError(f"not a UTF-8 text file ({e.reason} at byte {e.start})", path=path)
    try:
        records = list(csv.reader(io.StringIO(text, newline="")))
    except csv.Error as e:
        raise SpftInputError(f"not a valid CSV file: {e}", path=path)
    # Only blank lines are skipped; a line of empty cells is a row (and an error).
    lines = [(k, r) for k, r in enumerate(records) if len(r) > 1 or (r and r[0].strip())]
    if not lines:
        raise SpftInputError(f"empty file; expected {what} with a header line", path=path)
    header_index, header = lines[0]
    columns = tuple(c.strip() for c in header)
    for k, name in enumerate(columns):
        if name == "":
            raise SpftInputError(f"column {k + 1} of the header has no name", path=path)
        if name in columns[:k]:
            raise SpftInputError("column name appears twice in the header", path=path, field=name)
    lower = {c.lower(): c for c in columns}
    for name in required:
        if name not in columns:
            hint = f" (found {lower[name.lower()]!r}: names are case-sensitive)" if name.lower() in lower else ""
            raise SpftInputError(f"missing column{hint}; expected {what}", path=path, field=name)
    data, rows = [], []
    for k, r in lines[1:]:
        row = k - header_index
        if len(r) != len(columns):
            raise SpftInputError(f"has {len(r)} fields, the header has {len(columns)}", path=path, row=row)
        data.append(r)
        rows.append(row)
    if not data:
        raise SpftInputError(f"no data rows after the header; expected {what}", path=path)
    return Table(path=str(path), columns=columns, records=data, rows=rows)


@dataclass(frozen=True)
class LimbLog:
    """A limb log: times, lengths and forces, plus the other columns as text.

    Attributes:
        path: The file it came from.
        t: Times, (n,), s.
        lengths: Limb lengths, (n, 6), m; NaN where a reading was missing
            (only when read with ``allow_nonfinite``).
        forces: Limb forces, (n, 6), N, tension positive; NaN likewise.
        extra: The other columns, name -> cells, in file order.
        rows: 1-based data row number of each sample, (n,).
    """

    path: str
    t: np.ndarray
    lengths: np.ndarray
    forces: np.ndarray
    extra: dict[str, list[str]]
    rows: np.ndarray

    def __len__(self) -> int:
        return self.t.shape[0]

    @property
    def nonfinite(self) -> np.ndarray:
        """(n,) bool: a length or force of the row is NaN or infinite."""
        return ~(np.all(np.isfinite(self.lengths), axis=1) & np.all(np.isfinite(self.forces), axis=1))


def read_log(path: Path | str, *, allow_nonfinite: bool = False) -> LimbLog:
    """Read a limb log (``t, l1..l6, f1..f6`` plus any other columns).

    Args:
        path: The CSV file.
        allow_nonfinite: Accept NaN, inf or empty length and force cells (as
            NaN/inf); otherwise they are input errors. ``t`` must always be a
            finite number.

    Raises:
        SpftInputError: naming file, row and column of the first bad cell.
    """
    what = "a limb log with columns t, l1..l6 (m), f1..f6 (N, tension positive)"
    table = read_table(path, LOG_COLUMNS, what=what)
    t = table.numbers(TIME_COLUMN)
    lengths = np.column_stack([table.numbers(c, allow_nonfinite=allow_nonfinite) for c in LENGTH_COLUMNS])
    forces = np.column_stack([table.numbers(c, allow_nonfinite=allow_nonfinite) for c in FORCE_COLUMNS])
    extra = {c: table.cells(c) for c in table.columns if c not in LOG_COLUMNS}
    return LimbLog(
        path=table.path, t=t, lengths=lengths, forces=forces, extra=extra, rows=np.array(table.rows, dtype=int)
    )


def format_log_csv(t, lengths, forces, extra: dict[str, list] | None = None) -> str:
    """A limb log as CSV text (used to write synthetic logs), floats exact."""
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
        counts = Counter(s.value for s in self.status)
        return {s.value: counts[s.value] for s in FkStatus if counts[s.value]}

    def summary_line(self) -> str:
        """One line: rows, how many are ok, failures by status, compensation."""
        counts = self.status_counts()
        n_ok = counts.pop(FkStatus.OK.value, 0)
        failed = ", ".join(f"{k} {v}" for k, v in counts.items()) or "none"
        comp = "gravity-compensated" if self.compensated else "not compensated (raw G f)"
        return f"{len(self.status)} rows: {n_ok} ok; not ok: {failed}; {comp}"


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


def check_extra_columns(log: LimbLog) -> None:
    """Extra columns must not collide with the columns an estimate writes."""
    for name in log.extra:
        if name in ESTIMATE_COLUMNS:
            raise SpftInputError(
                "this column name is one that 'spft estimate' writes; rename it in the log",
                path=log.path,
                field=name,
            )


def format_estimate_csv(est: LogEstimate) -> str:
    """The estimate as CSV text: t, pose, wrench, status, then the log's extra columns."""
    check_extra_columns(est.log)
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(list(ESTIMATE_COLUMNS) + list(est.log.extra))
    numbers = np.column_stack([est.log.t, est.poses, est.wrenches]).tolist()
    extras = list(zip(*est.log.extra.values(), strict=True)) if est.log.extra else [()] * len(numbers)
    for values, s, more in zip(numbers, est.status, extras, strict=True):
        w.writerow(["" if v != v else repr(v) for v in values] + [s.value] + list(more))
    return out.getvalue()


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


def read_estimate_wrenches(path: Path | str) -> EstimateWrenches:
    """Read the wrenches of the ``status == ok`` rows of an ``spft estimate`` output.

    Raises:
        SpftInputError: a column is missing, a status is unknown, or an ok
            row's wrench cell is not a finite number.
    """
    what = "an 'spft estimate' output with columns Fx..Mz and status"
    table = read_table(path, (*WRENCH_COLUMNS, STATUS_COLUMN), what=what)
    accepted = {s.value: s for s in FkStatus}
    statuses = []
    for cell, row in zip(table.cells(STATUS_COLUMN), table.rows, strict=True):
        s = cell.strip()
        if s not in accepted:
            raise SpftInputError(
                f"unknown status {s!r}; accepted: {', '.join(accepted)}", path=table.path, row=row, field=STATUS_COLUMN
            )
        statuses.append(s)
    ok = [j for j, s in enumerate(statuses) if s == FkStatus.OK.value]
    if ok:
        W = np.column_stack([table.numbers(c, select=ok) for c in WRENCH_COLUMNS])
    else:
        W = np.empty((0, 6))
    counts = Counter(statuses)
    return EstimateWrenches(
        path=table.path, wrenches=W, status_counts={s.value: counts[s.value] for s in FkStatus if counts[s.value]}
    )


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
    poses = np.asarray(poses, dtype=float)
    labels = np.empty(poses.shape[0], dtype=int)
    group, anchor = 0, poses[0]
    for k, q in enumerate(poses):
        d = np.abs(q - anchor)
        if d[:3].max() > translation_tolerance or d[3:].max() > rotation_tolerance:
            group, anchor = group + 1, q
        labels[k] = group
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
    log: LimbLog,
    *,
    group_tolerance: tuple[float, float] = DEFAULT_GROUP_TOLERANCE,
    min_rows_per_pose: int = 1,
    gravity_model: str = "paper",
) -> LogCalibration:
    """Identify the gravity model from an unloaded log.

    Rows are grouped into static poses: by the ``pose_id`` (else ``pose``)
    column when there is one, else by consecutive rows whose FK poses agree
    within ``group_tolerance``. Each group's lengths and forces are averaged
    and FK + G f is taken of the means: G is linear in f, and over a group
    spread below the tolerance FK of the mean lengths differs from the mean
    of per-row poses only to second order, so this is the paper's average of
    the readings at each pose.

    Args:
        geometry: The platform.
        log: An unloaded log, read strictly (every cell finite).
        group_tolerance: (m, rad) tolerance of the consecutive grouping.
        min_rows_per_pose: Groups with fewer rows are dropped (transit rows
            between static poses form small groups).
        gravity_model: "paper" or "extended" (``core.gravity.MODEL_KINDS``).

    Raises:
        SpftInputError: lengths no pose can produce (naming the row), fewer
            than 3 poses, or poses that do not determine the model.
    """
    if np.any(log.nonfinite):
        # read_log without allow_nonfinite never gets here; a caller building
        # a LimbLog by hand might.
        row = int(log.rows[np.flatnonzero(log.nonfinite)[0]])
        raise SpftInputError("non-finite length or force; calibration needs every reading", path=log.path, row=row)
    per_row = estimate_batch(geometry, log.lengths, log.forces)
    for j, s in enumerate(per_row.status):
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
    id_column = next((c for c in POSE_ID_COLUMNS if c in log.extra), None)
    if id_column is not None:
        for cell, row in zip(log.extra[id_column], log.rows, strict=True):
            if cell.strip() == "":
                raise SpftInputError("empty pose label", path=log.path, row=int(row), field=id_column)
        labels = group_by_label(log.extra[id_column])
        grouping = f"grouped by column '{id_column}'"
    else:
        dt, dr = group_tolerance
        labels = group_consecutive_poses(per_row.poses, dt, dr)
        grouping = f"consecutive rows within {dt * 1e3:g} mm and {math.degrees(dr):g} deg"
    n_groups = int(labels.max()) + 1
    sizes = np.bincount(labels, minlength=n_groups)
    keep = np.flatnonzero(sizes >= min_rows_per_pose)
    mean_lengths = np.array([log.lengths[labels == g].mean(axis=0) for g in keep]).reshape(-1, 6)
    mean_forces = np.array([log.forces[labels == g].mean(axis=0) for g in keep]).reshape(-1, 6)
    if keep.size < 3:
        raise SpftInputError(
            f"found {keep.size} poses ({grouping}, at least {min_rows_per_pose} rows each);"
            " the gravity model needs at least 3 poses with different tilts",
            path=log.path,
        )
    means = estimate_batch(geometry, mean_lengths, mean_forces)
    for k, s in enumerate(means.status):
        if s not in _SOLVED:
            first = int(log.rows[np.flatnonzero(labels == keep[k])[0]])
            raise SpftInputError(
                f"the mean lengths of the pose starting at row {first} have no FK solution ({s.value});"
                " do its rows belong to one pose?",
                path=log.path,
            )
    try:
        ident = identify_gravity(means.poses, means.wrenches, model=gravity_model, geometry=geometry)
    except ValueError as e:
        raise SpftInputError(f"cannot identify the gravity model: {e}", path=log.path)
    return LogCalibration(
        identification=ident,
        grouping=grouping,
        n_rows=len(log),
        rows_per_pose=sizes[keep],
        poses=means.poses,
        wrenches=means.wrenches,
        dropped_groups=int(n_groups - keep.size),
    )
