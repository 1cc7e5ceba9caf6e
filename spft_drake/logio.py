"""Limb logs on disk: CSV, Parquet, LCM logs and ROS 2 bags in, CSV and Parquet out, streamed in chunks.

The formats (``log_format`` picks one from the file name, or ``--format``):

- **CSV**: a header naming at least ``t, l1..l6, f1..f6`` (s, m, N), any
  column order, whitespace around names and numbers ignored, other columns
  carried through as text. Read with pyarrow's multithreaded streaming CSV
  reader; a block it cannot take (a cell that is not a number, a row of the
  wrong length, a blank line, bytes that are not UTF-8) is read again by the
  plain ``csv`` module from that block on, which either names the file, row
  and field of the bad cell or, for blank lines, goes on with the rows
  numbered as lines are (row N is line N + 1 of a file with no quoted line
  breaks).
- **Parquet**: the same column names; the readings may be any numeric type,
  nulls are missing readings; other columns keep their types.
- **LCM**: an ``lcm-logger`` file (``lcm.EventLog``). The events on the status
  channel of the driver config (``spft_lcm.stewart_status``) are the rows:
  ``t`` is the machine's ``utime``, ``l``/``f`` its readings; the columns
  ``lcm_event`` (event number in the file), ``lcm_time`` (logger clock, s),
  ``status_sequence``, ``status_command_sequence``, ``status_protective_stop``
  and ``status_flag1..6`` come along. An event that does not decode is a row
  with no readings (a missing reading: ``nonfinite`` in an estimate, an error
  naming its row in a calibration), timed by the logger's clock.
- **ROS 2 bag** (rosbag2: a folder with ``metadata.yaml`` and MCAP or sqlite3
  storage, or one ``.mcap`` file): the ``sensor_msgs/msg/JointState``
  messages on a topic (``--topic``, default ``rosbag.LIMB_TOPIC``) are the
  rows: ``t`` is the header stamp, ``l``/``f`` the six joints' ``position``
  and ``effort`` (``spft_drake.rosbag``); row N is the topic's message N. A
  NaN or inf reading is a missing reading as in the other formats; a stamp
  that goes back, or not six named joints, is an error.

Rows are numbered from 1 (header excluded) in ``SpftInputError``. Memory is
bounded by the chunk size whatever the log's length; ``read_log`` gathers all
chunks for small logs and tests.
"""

from __future__ import annotations

import csv
import io
import math
import os
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

from spft_drake.errors import SpftInputError
from spft_drake.fileio import atomic_output
from spft_drake.rosbag import LIMB_TOPIC, is_bag, iter_joint_states

TIME_COLUMN = "t"
LENGTH_COLUMNS = tuple(f"l{i}" for i in range(1, 7))
FORCE_COLUMNS = tuple(f"f{i}" for i in range(1, 7))
LOG_COLUMNS = (TIME_COLUMN, *LENGTH_COLUMNS, *FORCE_COLUMNS)
LOG_FORMATS = ("csv", "parquet", "lcm", "rosbag")
#: Rows per chunk (about 10 MB of CSV, 3 MB of readings in memory).
CHUNK_ROWS = 65536
_CSV_BLOCK = 1 << 23
_LOG_WHAT = "a limb log with columns t, l1..l6 (m), f1..f6 (N, tension positive)"
#: Extra columns of a log read from LCM.
LCM_COLUMNS = (
    "lcm_event",
    "lcm_time",
    "status_sequence",
    "status_command_sequence",
    "status_protective_stop",
    *(f"status_flag{i}" for i in range(1, 7)),
)


def log_format(path, fmt: str | None = None) -> str:
    """The format of a log file: ``fmt`` if given, else from its name (CSV unless it says otherwise)."""
    if fmt is not None:
        if fmt not in LOG_FORMATS:
            raise SpftInputError(f"unknown format {fmt!r}; accepted: {', '.join(LOG_FORMATS)}", field="--format")
        return fmt
    name = Path(path).name.lower()
    if is_bag(path):
        return "rosbag"
    if name.endswith((".parquet", ".pq")):
        return "parquet"
    if name.endswith((".lcm", ".lcmlog")) or name.startswith("lcmlog"):
        return "lcm"
    return "csv"


def output_format(path) -> str:
    """The format an output file gets from its name: Parquet for .parquet/.pq, else CSV (stdout: CSV)."""
    return "parquet" if path is not None and log_format(path) == "parquet" else "csv"


@dataclass(frozen=True)
class LimbLog:
    """A limb log, or a chunk of one: times, lengths and forces, plus the other columns.

    Attributes:
        path: The file it came from.
        t: Times, (n,), s.
        lengths: Limb lengths, (n, 6), m; NaN where a reading was missing
            (only when read with ``allow_nonfinite``).
        forces: Limb forces, (n, 6), N, tension positive; NaN likewise.
        extra: The other columns, name -> values (lists of text from
            ``read_log``; pyarrow arrays in streamed chunks), in file order.
        rows: 1-based data row number of each sample, (n,).
    """

    path: str
    t: np.ndarray
    lengths: np.ndarray
    forces: np.ndarray
    extra: dict
    rows: np.ndarray

    def __len__(self) -> int:
        return self.t.shape[0]

    @property
    def nonfinite(self) -> np.ndarray:
        """(n,) bool: a length or force of the row is NaN or infinite."""
        return ~(np.all(np.isfinite(self.lengths), axis=1) & np.all(np.isfinite(self.forces), axis=1))


# --------------------------------------------------------------------------- CSV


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
    """Read a whole CSV file with a header as text (the plain reader); check the required columns.

    Raises:
        SpftInputError: the file cannot be read, is empty, has no data rows, a
            required column is missing, a column name is empty or repeated, or
            a row has a different number of fields than the header.
    """
    path = Path(path)
    columns, header_index = csv_header(path, required, what=what)
    data, rows = [], []
    for records, numbers in _plain_chunks(path, columns, header_index, 0, CHUNK_ROWS):
        data += records
        rows += numbers
    if not data:
        raise SpftInputError(f"no data rows after the header; expected {what}", path=path)
    return Table(path=str(path), columns=columns, records=data, rows=rows)


def check_header(columns, required, path, what: str) -> None:
    """Column names must be non-empty and unique, and the required ones there (case hint if not)."""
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


def _records(path: Path) -> Iterator[tuple[int, list[str]]]:
    """(record index, cells) of a CSV file, streamed; read errors as SpftInputError."""
    try:
        # utf-8-sig: spreadsheet programs often start a CSV with a byte-order mark.
        f = open(path, encoding="utf-8-sig", newline="")  # noqa: SIM115 (closed below)
    except OSError as e:
        raise SpftInputError(f"cannot read file: {e.strerror}", path=path)
    with f:
        k = -1
        try:
            for k, record in enumerate(csv.reader(f)):
                yield k, record
        except csv.Error as e:
            raise SpftInputError(f"not a valid CSV file: {e}", path=path)
        except UnicodeDecodeError as e:
            raise SpftInputError(f"not a UTF-8 text file ({e.reason} after row {max(k, 0)})", path=path)
        except OSError as e:
            raise SpftInputError(f"cannot read file: {e.strerror}", path=path)


def _is_blank(record: list[str]) -> bool:
    # Only blank lines are skipped; a line of empty cells is a row (and an error).
    return not (len(record) > 1 or (record and record[0].strip()))


def csv_header(path, required, *, what: str) -> tuple[tuple[str, ...], int]:
    """(stripped column names, record index of the header line) of a CSV file, checked."""
    path = Path(path)
    for k, record in _records(path):
        if not _is_blank(record):
            columns = tuple(c.strip() for c in record)
            check_header(columns, required, path, what)
            return columns, k
    raise SpftInputError(f"empty file; expected {what} with a header line", path=path)


class _Retry(Exception):
    """The fast reader gave up; read again with the plain one after this many data rows."""

    def __init__(self, rows_done: int):
        self.rows_done = rows_done


def _plain_chunks(path: Path, columns, header_index, skip_rows: int, chunk_rows: int):
    """(records, row numbers) chunks after the header, the first ``skip_rows`` data rows skipped."""
    records, rows, seen = [], [], 0
    for k, record in _records(path):
        if k <= header_index or _is_blank(record):
            continue
        seen += 1
        if seen <= skip_rows:
            continue
        row = k - header_index
        if len(record) != len(columns):
            raise SpftInputError(f"has {len(record)} fields, the header has {len(columns)}", path=path, row=row)
        records.append(record)
        rows.append(row)
        if len(records) >= chunk_rows:
            yield records, rows
            records, rows = [], []
    if records:
        yield records, rows


def _plain_log(path: Path, columns, records, rows, allow_nonfinite: bool) -> LimbLog:
    """A chunk of text records as a LimbLog, every bad cell named (``Table.numbers``)."""
    table = Table(path=str(path), columns=columns, records=records, rows=rows)
    t = table.numbers(TIME_COLUMN)
    lengths = np.column_stack([table.numbers(c, allow_nonfinite=allow_nonfinite) for c in LENGTH_COLUMNS])
    forces = np.column_stack([table.numbers(c, allow_nonfinite=allow_nonfinite) for c in FORCE_COLUMNS])
    extra = {c: pa.array(table.cells(c), type=pa.string()) for c in columns if c not in LOG_COLUMNS}
    return LimbLog(str(path), t, lengths, forces, extra, np.array(rows, dtype=np.int64))


def _floats(column) -> np.ndarray:
    """A float64 Arrow column as numpy, nulls as NaN."""
    column = column.cast(pa.float64()) if column.type != pa.float64() else column
    return column.to_numpy(zero_copy_only=False) if column.null_count == 0 else column.fill_null(math.nan).to_numpy()


def _arrow_log(path: Path, batch, columns, first_row: int, allow_nonfinite: bool) -> LimbLog:
    n = batch.num_rows
    t = _floats(batch.column(TIME_COLUMN))
    lengths = np.column_stack([_floats(batch.column(c)) for c in LENGTH_COLUMNS])
    forces = np.column_stack([_floats(batch.column(c)) for c in FORCE_COLUMNS])
    extra = {c: batch.column(c) for c in columns if c not in LOG_COLUMNS}
    log = LimbLog(str(path), t, lengths, forces, extra, np.arange(first_row, first_row + n, dtype=np.int64))
    if not np.all(np.isfinite(t)) or (not allow_nonfinite and np.any(log.nonfinite)):
        raise _Retry(first_row - 1)  # the plain reader names the cell
    return log


def _iter_csv(path: Path, *, allow_nonfinite: bool, chunk_rows: int) -> Iterator[LimbLog]:
    columns, header_index = csv_header(path, LOG_COLUMNS, what=_LOG_WHAT)
    types = {c: (pa.float64() if c in LOG_COLUMNS else pa.string()) for c in columns}
    done = 0
    try:
        reader = pacsv.open_csv(
            path,
            read_options=pacsv.ReadOptions(
                column_names=list(columns), skip_rows=header_index + 1, block_size=_CSV_BLOCK
            ),
            parse_options=pacsv.ParseOptions(ignore_empty_lines=False),
            convert_options=pacsv.ConvertOptions(
                column_types=types, null_values=[""], strings_can_be_null=False, quoted_strings_can_be_null=False
            ),
        )
        for batch in reader:
            for start in range(0, batch.num_rows, chunk_rows):
                part = batch.slice(start, chunk_rows)
                log = _arrow_log(path, part, columns, done + 1, allow_nonfinite)
                done += part.num_rows
                yield log
        if done == 0:
            raise SpftInputError(f"no data rows after the header; expected {_LOG_WHAT}", path=path)
        return
    except _Retry as retry:
        done = retry.rows_done
    except (pa.ArrowInvalid, UnicodeDecodeError):
        pass
    except OSError as e:
        raise SpftInputError(f"cannot read file: {e.strerror or e}", path=path)
    seen = done
    for records, rows in _plain_chunks(path, columns, header_index, done, chunk_rows):
        seen += len(records)
        yield _plain_log(path, columns, records, rows, allow_nonfinite)
    if seen == 0:
        raise SpftInputError(f"no data rows after the header; expected {_LOG_WHAT}", path=path)


# --------------------------------------------------------------------------- Parquet


def _iter_parquet(path: Path, *, allow_nonfinite: bool, chunk_rows: int) -> Iterator[LimbLog]:
    try:
        f = pq.ParquetFile(path)
    except OSError as e:
        raise SpftInputError(f"cannot read file: {e.strerror or e}", path=path)
    except (pa.ArrowException, ValueError) as e:
        raise SpftInputError(f"not a Parquet file ({' '.join(str(e).split())})", path=path)
    columns = tuple(f.schema_arrow.names)
    check_header(columns, LOG_COLUMNS, path, _LOG_WHAT)
    for name in LOG_COLUMNS:
        kind = f.schema_arrow.field(name).type
        if not (pa.types.is_floating(kind) or pa.types.is_integer(kind)):
            raise SpftInputError(f"has type {kind}, expected numbers; expected {_LOG_WHAT}", path=path, field=name)
    done = 0
    try:
        for batch in f.iter_batches(batch_size=chunk_rows):
            log = LimbLog(
                str(path),
                _floats(batch.column(TIME_COLUMN)),
                np.column_stack([_floats(batch.column(c)) for c in LENGTH_COLUMNS]),
                np.column_stack([_floats(batch.column(c)) for c in FORCE_COLUMNS]),
                {c: batch.column(c) for c in columns if c not in LOG_COLUMNS},
                np.arange(done + 1, done + 1 + batch.num_rows, dtype=np.int64),
            )
            _check_numbers(log, allow_nonfinite)
            done += batch.num_rows
            yield log
    except (pa.ArrowException, OSError) as e:
        raise SpftInputError(f"cannot read Parquet data after row {done} ({' '.join(str(e).split())})", path=path)
    if done == 0:
        raise SpftInputError(f"no data rows; expected {_LOG_WHAT}", path=path)


def _check_numbers(log: LimbLog, allow_nonfinite: bool) -> None:
    """Bad readings of a typed chunk, named: t always finite, l and f too unless missing readings are allowed."""
    bad_t = np.flatnonzero(~np.isfinite(log.t))
    if bad_t.size:
        j = int(bad_t[0])
        raise SpftInputError(f"{log.t[j]!r} is not a finite time", path=log.path, row=int(log.rows[j]), field="t")
    if allow_nonfinite:
        return
    values = np.hstack([log.lengths, log.forces])
    bad = np.argwhere(~np.isfinite(values))
    if bad.size:
        j, k = (int(v) for v in bad[0])
        name = (LENGTH_COLUMNS + FORCE_COLUMNS)[k]
        v = values[j, k]
        what = "missing (null)" if math.isnan(v) else f"{v!r} is not a finite number"
        raise SpftInputError(what, path=log.path, row=int(log.rows[j]), field=name)


# --------------------------------------------------------------------------- LCM


def _iter_lcm(path: Path, *, allow_nonfinite: bool, chunk_rows: int, channel: str) -> Iterator[LimbLog]:
    import lcm

    from spft_drake.hardware.lcmtypes.spft_lcm import stewart_status

    try:
        events = lcm.EventLog(str(path), "r")
    except (OSError, ValueError) as e:
        raise SpftInputError(f"cannot read LCM log: {e}", path=path)
    sink = StatusRows(str(path))
    number = -1
    try:
        for number, event in enumerate(events):
            if event.channel != channel:
                continue
            try:
                msg = stewart_status.decode(event.data)
            except Exception:  # lcm-gen raises ValueError (fingerprint), struct.error (short), ...
                msg = None
            sink.add(msg, event_number=number, logger_utime=event.timestamp)
            if len(sink) >= chunk_rows:
                yield sink.take(allow_nonfinite, channel)
    except OSError as e:  # a truncated or corrupt event log
        raise SpftInputError(f"LCM log unreadable after event {number + 1}: {e}", path=path)
    finally:
        events.close()
    if len(sink):
        yield sink.take(allow_nonfinite, channel)
    elif sink.rows_done == 0:
        raise SpftInputError(f"no events on channel {channel!r}; expected spft_lcm.stewart_status there", path=path)


class StatusRows:
    """stewart_status messages gathered into LimbLog chunks (LCM logs, and what runs record)."""

    def __init__(self, path: str):
        self.path = path
        self.rows_done = 0
        self._rows: list = []

    def __len__(self) -> int:
        return len(self._rows)

    def add(self, msg, *, event_number: int, logger_utime: int) -> None:
        self._rows.append((msg, event_number, logger_utime))

    def take(self, allow_nonfinite: bool, channel: str) -> LimbLog:
        rows, self._rows = self._rows, []
        n = len(rows)
        nan6 = [math.nan] * 6
        t = np.array([m.utime * 1e-6 if m is not None else u * 1e-6 for m, _, u in rows])
        lengths = np.array([m.limb_lengths if m is not None else nan6 for m, _, _ in rows], dtype=float).reshape(n, 6)
        forces = np.array([m.limb_forces if m is not None else nan6 for m, _, _ in rows], dtype=float).reshape(n, 6)
        numbers = np.arange(self.rows_done + 1, self.rows_done + 1 + n, dtype=np.int64)
        if not allow_nonfinite:
            garbled = [j for j, (m, _, _) in enumerate(rows) if m is None]
            if garbled:
                j = garbled[0]
                raise SpftInputError(
                    f"event {rows[j][1] + 1} does not decode as spft_lcm.stewart_status: no readings",
                    path=self.path,
                    row=int(numbers[j]),
                    field=channel,
                )
        self.rows_done += n

        def ints(values):
            return pa.array(values, type=pa.int64())

        extra = {
            "lcm_event": ints([e + 1 for _, e, _ in rows]),
            "lcm_time": pa.array([u * 1e-6 for _, _, u in rows], type=pa.float64()),
            "status_sequence": ints([m.sequence if m is not None else None for m, _, _ in rows]),
            "status_command_sequence": ints([m.command_sequence if m is not None else None for m, _, _ in rows]),
            "status_protective_stop": ints([int(m.protective_stop) if m is not None else None for m, _, _ in rows]),
        }
        for i in range(6):
            extra[f"status_flag{i + 1}"] = ints([m.limb_flags[i] if m is not None else None for m, _, _ in rows])
        log = LimbLog(self.path, t, lengths, forces, extra, numbers)
        _check_numbers(log, allow_nonfinite)
        return log


# --------------------------------------------------------------------------- ROS 2 bags


def _iter_rosbag(path: Path, *, allow_nonfinite: bool, chunk_rows: int, topic: str) -> Iterator[LimbLog]:
    for t, lengths, forces, index in iter_joint_states(
        path, topic=topic, allow_nonfinite=allow_nonfinite, chunk_rows=chunk_rows
    ):
        yield LimbLog(str(path), t, lengths, forces, {}, index)


# --------------------------------------------------------------------------- reading


def iter_log(
    path,
    *,
    fmt: str | None = None,
    allow_nonfinite: bool = False,
    chunk_rows: int = CHUNK_ROWS,
    channel: str | None = None,
    topic: str | None = None,
) -> Iterator[LimbLog]:
    """Stream a limb log in chunks (see the module docstring for the formats).

    Args:
        path: The file.
        fmt: "csv", "parquet" or "lcm"; None: from the file name.
        allow_nonfinite: Accept NaN, inf or empty length and force cells (as
            NaN/inf): missing readings. ``t`` must always be a finite number.
        chunk_rows: Rows per chunk (at most).
        channel: The status channel of an LCM log (default: the driver
            config's default, ``SPFT_STATUS``).
        topic: The JointState topic of a ROS 2 bag (default ``LIMB_TOPIC``).

    Raises:
        SpftInputError: naming file, row and column of the first bad cell.
    """
    path = Path(path)
    kind = log_format(path, fmt)
    if kind == "parquet":
        return _iter_parquet(path, allow_nonfinite=allow_nonfinite, chunk_rows=chunk_rows)
    if kind == "lcm":
        if channel is None:
            from spft_drake.hardware.config import StewartDriverConfig

            channel = StewartDriverConfig().status_channel
        return _iter_lcm(path, allow_nonfinite=allow_nonfinite, chunk_rows=chunk_rows, channel=channel)
    if kind == "rosbag":
        return _iter_rosbag(path, allow_nonfinite=allow_nonfinite, chunk_rows=chunk_rows, topic=topic or LIMB_TOPIC)
    return _iter_csv(path, allow_nonfinite=allow_nonfinite, chunk_rows=chunk_rows)


def prefetch(chunks, depth: int = 2):
    """Iterate ``chunks`` with the next ``depth`` read ahead in a thread (pyarrow reads without the GIL).

    An exception in the reader is raised here, at the chunk where it happened.
    """
    import queue
    import threading

    ahead: queue.Queue = queue.Queue(maxsize=depth)
    done = object()
    stop = threading.Event()

    def read():
        try:
            for chunk in chunks:
                if stop.is_set():
                    return
                ahead.put((chunk, None))
            ahead.put((done, None))
        except BaseException as e:  # handed to the consumer
            ahead.put((None, e))

    thread = threading.Thread(target=read, daemon=True)
    thread.start()
    try:
        while True:
            chunk, error = ahead.get()
            if error is not None:
                raise error
            if chunk is done:
                return
            yield chunk
    finally:
        stop.set()
        while thread.is_alive():  # let a blocked reader finish its put
            try:
                ahead.get_nowait()
            except queue.Empty:
                thread.join(0.01)


def concat_logs(chunks, path: str = "") -> LimbLog:
    """One LimbLog of chunks, extra columns as lists of text (as a CSV reader reads them)."""
    chunks = list(chunks)
    if not chunks:
        raise ValueError("no chunks")
    extra = {}
    for name in chunks[0].extra:
        values = pa.chunked_array([c.extra[name] for c in chunks])
        extra[name] = [None if v is None else str(v) for v in values.to_pylist()]
    return LimbLog(
        chunks[0].path or path,
        np.concatenate([c.t for c in chunks]),
        np.vstack([c.lengths for c in chunks]),
        np.vstack([c.forces for c in chunks]),
        extra,
        np.concatenate([c.rows for c in chunks]),
    )


def read_log(
    path, *, allow_nonfinite: bool = False, fmt: str | None = None, channel: str | None = None, topic: str | None = None
) -> LimbLog:
    """A whole limb log in memory (``iter_log`` gathered); extra columns as lists of text."""
    return concat_logs(iter_log(path, fmt=fmt, allow_nonfinite=allow_nonfinite, channel=channel, topic=topic))


# --------------------------------------------------------------------------- writing


def _float_array(values) -> pa.Array:
    """Floats with NaN as null: an empty CSV cell, a Parquet null."""
    values = np.asarray(values, dtype=float)
    mask = np.isnan(values)
    return pa.array(values, mask=mask if mask.any() else None, type=pa.float64())


def arrow_table(columns: dict) -> pa.Table:
    """A table of name -> numpy floats (NaN: empty), a pyarrow array, or a list of text."""
    arrays = {}
    for name, values in columns.items():
        if isinstance(values, (pa.Array, pa.ChunkedArray)):
            arrays[name] = values
        elif isinstance(values, np.ndarray) and values.dtype.kind == "f":
            arrays[name] = _float_array(values)
        else:
            arrays[name] = pa.array(values)
    return pa.table(arrays)


def csv_text(columns: dict) -> str:
    """``arrow_table`` columns as CSV text, as ``TableWriter`` writes them (for small tables and tests)."""
    table = arrow_table(columns)
    out = io.BytesIO()
    _PlainCsvWriter(out).write_table(table)
    return ",".join(table.column_names) + "\n" + out.getvalue().decode()


class TableWriter:
    """Write a table chunk by chunk, atomically: CSV or Parquet, to a file or (CSV) to stdout.

    The rows go to a temporary file beside the output (stdout: a temporary
    file, copied out at the end), renamed into place only by ``close``; an
    exception before that (``abort``, or leaving a ``with`` block by one)
    removes it and leaves any existing output untouched.
    """

    def __init__(self, path, fmt: str | None = None):
        self.path = None if path is None else Path(path)
        self.format = output_format(self.path) if fmt is None else fmt
        self._context = atomic_output(self.path)
        try:
            self._tmp = self._context.__enter__()
        except OSError as e:
            raise SpftInputError(f"cannot write file: {e.strerror}", path=path)
        self._writer = None
        self._columns = None

    def write(self, columns: dict) -> None:
        """One chunk of ``arrow_table`` columns."""
        table = arrow_table(columns)
        try:
            if self._writer is None:
                self._columns = table.column_names
                self._schema = table.schema
                if self.format == "parquet":
                    # Dictionary encoding for text only: on noisy floats it costs time and saves nothing.
                    text = [f.name for f in table.schema if pa.types.is_string(f.type)]
                    self._writer = pq.ParquetWriter(self._tmp, table.schema, use_dictionary=text or False)
                else:
                    # The header unquoted (plain names), the rows by pyarrow.
                    with open(self._tmp, "w", encoding="utf-8", newline="") as f:
                        f.write(",".join(self._columns) + "\n")
                    self._sink = open(self._tmp, "ab")  # noqa: SIM115 (closed in close/abort)
                    self._writer = _PlainCsvWriter(self._sink)
            elif table.schema != self._schema:
                table = table.cast(self._schema)
            self._writer.write_table(table)
        except OSError as e:
            raise SpftInputError(f"cannot write file: {e.strerror or e}", path=self.path)

    def close(self) -> None:
        """Finish the file and move it into place (stdout: copy it out)."""
        if self._writer is not None:
            self._writer.close()
            if self.format == "csv":
                self._sink.close()
        try:
            self._context.__exit__(None, None, None)
        except OSError as e:
            raise SpftInputError(f"cannot write file: {e.strerror}", path=self.path)

    def abort(self) -> None:
        """Drop what was written; an existing output stays as it was."""
        try:
            if self._writer is not None:
                self._writer.close()
                if self.format == "csv":
                    self._sink.close()
        finally:
            self._context.__exit__(RuntimeError, RuntimeError("aborted"), None)

    def __enter__(self):
        return self

    def __exit__(self, kind, value, tb):
        if kind is None:
            self.close()
        else:
            self.abort()
        return False


class _PlainCsvWriter:
    """pyarrow's CSV writing, text unquoted unless a cell needs quotes (then that chunk is quoted)."""

    def __init__(self, sink):
        self._sink = sink

    def write_table(self, table) -> None:
        buffer = pa.BufferOutputStream()
        try:
            pacsv.write_csv(table, buffer, pacsv.WriteOptions(include_header=False, quoting_style="none"))
        except pa.ArrowInvalid:  # a comma, quote or line break in a text cell
            buffer = pa.BufferOutputStream()
            pacsv.write_csv(table, buffer, pacsv.WriteOptions(include_header=False, quoting_style="needed"))
        self._sink.write(buffer.getvalue())

    def close(self) -> None:
        pass


def write_log(path, t, lengths, forces, extra: dict | None = None) -> None:
    """Write a limb log (CSV or Parquet by the name), floats exact, atomically."""
    columns = {TIME_COLUMN: np.asarray(t, dtype=float)}
    lengths, forces = np.asarray(lengths, dtype=float), np.asarray(forces, dtype=float)
    for k, name in enumerate(LENGTH_COLUMNS):
        columns[name] = lengths[:, k]
    for k, name in enumerate(FORCE_COLUMNS):
        columns[name] = forces[:, k]
    for name, values in (extra or {}).items():
        if name in columns:
            raise ValueError(f"extra column {name!r} is a log column")
        columns[name] = values
    with TableWriter(path) as w:
        w.write(columns)


def estimated_rows(path, fmt: str) -> int | None:
    """About how many rows a log has (Parquet: exactly; CSV: from its size and first 64 KiB), for progress."""
    try:
        if fmt == "parquet":
            return pq.ParquetFile(path).metadata.num_rows
        size = os.path.getsize(path)
        with open(path, "rb") as f:
            head = f.read(1 << 16)
    except (OSError, pa.ArrowException):
        return None
    lines = head.count(b"\n")
    if fmt != "csv" or lines < 2:
        return None
    return int(size / (len(head) / lines))


def progress_bar(path, fmt: str, what: str):
    """A progress bar in rows on stderr (tqdm; off when stderr is not a terminal)."""
    from tqdm import tqdm

    return tqdm(
        total=estimated_rows(path, fmt), unit=" rows", unit_scale=True, desc=what, file=sys.stderr, disable=None
    )
