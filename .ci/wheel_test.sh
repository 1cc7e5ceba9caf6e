#!/usr/bin/env bash
# make wheel-test: the wheel, built from a clean checkout of HEAD and installed in a fresh environment
# outside the repository, runs the commands a user starts with from an unrelated folder.
#
# Each command must exit 0 with no "Traceback" on stderr, the package imported must be the wheel's (not an
# editable install), and nothing may be written into the environment's site-packages while they run (a
# listing of its files, sizes and times, before and after; Python's own __pycache__ left out). Drake and
# the other dependencies come from the package index (pip's cache makes a second run quicker).
#
#   PYTHON=python3.11 .ci/wheel_test.sh     # the interpreter to build the environment with
#   KEEP=1 .ci/wheel_test.sh                # keep the temporary folder (its path is printed)
set -euo pipefail

REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
PYTHON=${PYTHON:-python3}
WORK=$(mktemp -d "${TMPDIR:-/tmp}/spft-wheel-test.XXXXXX")
if [[ -n "${KEEP:-}" ]]; then
    trap 'echo "wheel-test: kept $WORK"' EXIT
else
    trap 'rm -rf "$WORK"' EXIT
fi
# Nothing of the checkout may leak in: no PYTHONPATH, no user site.
unset PYTHONPATH PYTHONHOME VIRTUAL_ENV
export PYTHONNOUSERSITE=1 MPLBACKEND=Agg MPLCONFIGDIR="$WORK/mpl"
say() { printf 'wheel-test: %s\n' "$*"; }

say "clean checkout of $(git -C "$REPO" rev-parse --short HEAD) (git archive) in $WORK/src"
mkdir -p "$WORK/src" "$WORK/dist" "$WORK/run"
git -C "$REPO" archive HEAD | tar -x -C "$WORK/src"

say "building the wheel"
"$PYTHON" -m pip wheel --quiet --no-deps -w "$WORK/dist" "$WORK/src"
WHEEL=$(ls "$WORK"/dist/spft_drake-*.whl)
say "built $(basename "$WHEEL")"

say "fresh environment $WORK/venv; installing the wheel and its dependencies"
"$PYTHON" -m venv "$WORK/venv"
VPY="$WORK/venv/bin/python"
"$VPY" -m pip install --quiet --upgrade pip # a pip that shows the license expression (pip show)
"$VPY" -m pip install --quiet "$WHEEL"
SITE=$("$VPY" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
export PATH="$WORK/venv/bin:$PATH"
rm -rf "$WORK/src" # the checkout is gone: only the wheel is left to read data from

listing() {
    find "$SITE" -name __pycache__ -prune -o -printf '%P %s %T@\n' | sort
}
listing >"$WORK/site-before.txt"

cd "$WORK/run"
FAILED=0
N=0
# run NAME COMMAND...: run it here, stdout and stderr to files; it must exit 0 with no traceback.
run() {
    local name=$1
    shift
    N=$((N + 1))
    local rc=0
    "$@" >"$WORK/$name.out" 2>"$WORK/$name.err" || rc=$?
    if ((rc != 0)) || grep -q Traceback "$WORK/$name.err"; then
        FAILED=$((FAILED + 1))
        say "FAIL (exit $rc) $name: $(head -n 1 <<<"$*")"
        tail -n 20 "$WORK/$name.err" | sed 's/^/    /'
    else
        say "ok   (exit $rc) $name: $(head -n 1 <<<"$*")"
        if [[ $1 == python ]]; then head -n 3 "$WORK/$name.out" | sed 's/^/    /'; fi
    fi
}

run where python -c '
import sys
from pathlib import Path
import spft_drake
site = Path(sys.argv[1]).resolve()
for p in (Path(spft_drake.__file__), spft_drake.MODELS_DIR, spft_drake.DIAGRAMS_DIR, spft_drake.data_dir("lcmtypes")):
    assert site in p.resolve().parents, f"{p} is not in the wheel installed in {site}"
print(spft_drake.__file__, spft_drake.MODELS_DIR, spft_drake.DIAGRAMS_DIR)
' "$SITE"
run version spft --version
run metadata python -c '
from importlib.metadata import metadata
m = metadata("spft_drake")
assert m["License-Expression"] == "BSD-3-Clause", m["License-Expression"]
print(m["Name"], m["Version"], m["License-Expression"])
'
run pip-show bash -c 'pip show spft_drake | tee /dev/stderr | grep -qx "License-Expression: BSD-3-Clause"'
run model spft model
run model-json spft model --json --model "$SITE/spft_drake/models/examples/compact_hexapod.yaml"

# A small loaded log of the reference platform (exact lengths and forces), as tests/test_cli.py makes one.
run make-log python -c '
import numpy as np
from spft_drake.core.geometry import REFERENCE_PLATFORM, load_platform
from spft_drake.core.gravity import GravityModel
from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.core.wrench import limb_forces_for_wrench
from spft_drake.logs import format_log_csv

g = load_platform(REFERENCE_PLATFORM)
rng = np.random.default_rng(0)
q = g.sample_workspace(20, rng)
W = rng.normal(0.0, 100.0, (20, 6)) + GravityModel(weight=g.platform.mass * g.gravity, barycenter=g.platform.barycenter).wrench(q)
open("log.csv", "w").write(format_log_csv(np.arange(20) * 1e-3, inverse_kinematics(g, q), limb_forces_for_wrench(g, q, W)))
'
run estimate spft estimate log.csv -o est.csv
run estimate-stdout spft estimate log.csv

run platform-new spft platform new -o p.yaml --name my_platform
run platform-check spft platform check p.yaml --samples 200

run scenario-list spft scenario list
run scenario-show spft scenario show alignment.yaml -o mine.yaml
run scenario-show-platform spft scenario show examples/compact_hexapod.yaml -o compact.yaml
run copied-platform spft model --model compact.yaml

# A scenario of one's own on a shipped base: a short calibration and a 1 mm alignment; the output goes
# where spft simulate puts it by default (out/simulate, under the current folder).
cat >short.yaml <<'EOF'
base: alignment.yaml
calibration: {n_poses: 8, timing: {settle_time: 0.2, average_time: 0.1}}
target_pose_offset: [0.001, 0.0, 0.0, 0.0, 0.0, 0.0]
max_alignment_time: 10
hold_after_aligned: 0.2
EOF
run simulate spft simulate short.yaml
run simulate-output test -s out/simulate/summary.json -a -s out/simulate/calibration.yaml
# One on the copy beside it (base: mine.yaml), with the calibration just made beside it too.
cp out/simulate/calibration.yaml cal.yaml
cat >fast.yaml <<'EOF'
base: mine.yaml
calibration: {run: false, file: cal.yaml}
target_pose_offset: [0.001, 0.0, 0.0, 0.0, 0.0, 0.0]
max_alignment_time: 10
hold_after_aligned: 0.2
EOF
run simulate-beside spft simulate fast.yaml -o out/fast
# Two platforms, one component, from the wheel's shipped cell: a 1 mm alignment.
run cooperative spft cooperative --no-replay -o out/coop --set 'target_pose_offset: [0.001, 0.0, 0.0, 0.0, 0.0, 0.0]
hold_after_aligned: 0.2'
run cooperative-output test -s out/coop/summary.json -a -s out/coop/cooperative_log.csv
run resolved-beside python -c '
from pathlib import Path
from spft_drake.alignment.resolved_run import load_alignment_scenario
from spft_drake.alignment.scenario import base_chain
import spft_drake
here = lambda *names: [Path(n).resolve() for n in names]
short = [p.resolve() for p in base_chain("short.yaml")]
assert short == [(spft_drake.DIAGRAMS_DIR / "alignment.yaml").resolve(), *here("short.yaml")], short
fast = [p.resolve() for p in base_chain("fast.yaml")]
assert fast == here("mine.yaml", "fast.yaml"), fast
s = load_alignment_scenario("fast.yaml")
assert s.calibration.file == str(*here("cal.yaml")), s.calibration.file
print("short.yaml:", *short, "fast.yaml:", *fast, "calibration:", s.calibration.file)
'

# The public API: the simulated station and one system.
run api python -c '
from spft_drake.core.geometry import REFERENCE_PLATFORM, load_platform
from spft_drake.stations import MakeStewartStation, load_scenario
from spft_drake.systems.wrench_estimation import WrenchEstimationSystem
station = MakeStewartStation(load_scenario())
system = WrenchEstimationSystem(load_platform(REFERENCE_PLATFORM))
print(station.get_name(), station.num_input_ports(), station.num_output_ports(), system.get_name())
'

listing >"$WORK/site-after.txt"
N=$((N + 1))
if diff -u "$WORK/site-before.txt" "$WORK/site-after.txt" >"$WORK/site.diff"; then
    say "ok   nothing written into $SITE ($(wc -l <"$WORK/site-after.txt") entries, before and after)"
else
    FAILED=$((FAILED + 1))
    say "FAIL written into $SITE:"
    grep '^[-+][^-+]' "$WORK/site.diff" | head -n 20 | sed 's/^/    /'
fi

PASSED=$((N - FAILED))
echo "$PASSED passed, $FAILED failed"
((FAILED == 0))
