"""Whole-process ``spft estimate`` on a long log: CSV and Parquet, against the plain CSV reader and writer.

    .venv/bin/python benchmarks/bench_offline_io.py [--rows 1000000] [--repeats 2]

Writes a seeded 1 kHz log (``bench_offline_chain.make_log``: a slow motion
across the workspace with encoder and load-cell noise) as CSV and Parquet,
then times, as separate processes, best of ``--repeats``:

- ``spft estimate LOG.csv -o OUT.csv`` and ``spft estimate LOG.parquet -o
  OUT.parquet`` (pyarrow's streaming reader and writer, in chunks);
- the baseline: the same chain with the plain ``csv``-module reader and
  ``repr`` writer the CLI had before (``logio.read_table`` + the per-cell
  conversion and ``csv.writer``), also as a whole process.

It prints microseconds per row, the ratio against the baseline and each
process's peak resident memory (GNU ``time``'s maximum RSS). Not a test:
it asserts nothing about time. Targets of issue 12 on a 2-core machine:
<= 5 us/row from CSV, <= 2 us/row from Parquet.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

BASELINE = r"""
import csv, io, sys
import numpy as np
from spft_drake.core.geometry import REFERENCE_PLATFORM, load_platform
from spft_drake.logio import read_table, LOG_COLUMNS, LENGTH_COLUMNS, FORCE_COLUMNS
from spft_drake.logs import estimate_log, LimbLog, ESTIMATE_COLUMNS
table = read_table(sys.argv[1], LOG_COLUMNS)
t = table.numbers("t")
lengths = np.column_stack([table.numbers(c, allow_nonfinite=True) for c in LENGTH_COLUMNS])
forces = np.column_stack([table.numbers(c, allow_nonfinite=True) for c in FORCE_COLUMNS])
log = LimbLog(table.path, t, lengths, forces, {}, np.arange(1, t.size + 1))
est = estimate_log(load_platform(REFERENCE_PLATFORM), log)
out = io.StringIO()
w = csv.writer(out, lineterminator="\n")
w.writerow(ESTIMATE_COLUMNS)
for values, s in zip(np.column_stack([est.log.t, est.poses, est.wrenches]).tolist(), est.status):
    w.writerow(["" if v != v else repr(v) for v in values] + [s.value])
open(sys.argv[2], "w").write(out.getvalue())
"""


def _run(argv) -> tuple[float, float]:
    """(wall seconds, peak RSS MiB) of one child process (GNU time's %M when there is one)."""
    timer = ["/usr/bin/time", "-f", "%M"] if os.path.exists("/usr/bin/time") else []
    t0 = time.perf_counter()
    done = subprocess.run(timer + argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, check=True)
    wall = time.perf_counter() - t0
    rss = float(done.stderr.strip().splitlines()[-1]) / 1024.0 if timer else float("nan")
    return wall, rss


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=1_000_000)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--no-baseline", action="store_true", help="skip the plain reader (slow on long logs)")
    args = parser.parse_args()

    from bench_offline_chain import make_log

    from spft_drake.core.geometry import REFERENCE_PLATFORM, load_platform
    from spft_drake.logio import write_log

    geometry = load_platform(REFERENCE_PLATFORM)
    _, lengths, forces, _ = make_log(geometry, args.rows, np.random.default_rng(12))
    t = np.arange(args.rows) / 1000.0
    spft = str(Path(sys.executable).with_name("spft"))
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        csv_log, pq_log = tmp / "log.csv", tmp / "log.parquet"
        write_log(csv_log, t, lengths, forces)
        write_log(pq_log, t, lengths, forces)
        cases = {
            "spft estimate, CSV -> CSV": [spft, "estimate", str(csv_log), "-o", str(tmp / "o.csv")],
            "spft estimate, Parquet -> Parquet": [spft, "estimate", str(pq_log), "-o", str(tmp / "o.parquet")],
        }
        if not args.no_baseline:
            script = tmp / "baseline.py"
            script.write_text(BASELINE)
            cases["baseline: plain csv reader + writer"] = [
                sys.executable,
                str(script),
                str(csv_log),
                str(tmp / "b.csv"),
            ]
        best = {name: (np.inf, 0.0) for name in cases}
        for _ in range(args.repeats):  # interleaved rounds; each case keeps its best
            for name, argv in cases.items():
                wall, rss = _run(argv)
                if wall < best[name][0]:
                    best[name] = (wall, rss)
        sizes = {"CSV": os.path.getsize(csv_log) / 2**20, "Parquet": os.path.getsize(pq_log) / 2**20}
    base = best.get("baseline: plain csv reader + writer", (np.nan, 0))[0]
    print(
        f"whole-process spft estimate on {args.rows:,} rows (log: CSV {sizes['CSV']:.0f} MiB, Parquet"
        f" {sizes['Parquet']:.0f} MiB), best of {args.repeats}, {os.cpu_count()} cores"
    )
    print(f"{'case':38s} {'us/row':>8s} {'vs baseline':>12s} {'peak RSS':>10s}")
    for name, (wall, rss) in best.items():
        print(f"{name:38s} {wall / args.rows * 1e6:8.2f} {base / wall:11.2f}x {rss:8.0f} MiB")
    print("targets (issue 12): <= 5 us/row from CSV, <= 2 us/row from Parquet")


if __name__ == "__main__":
    main()
