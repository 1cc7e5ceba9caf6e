"""``spft experiment pose-count --quick``: it runs, its outputs parse, and the fluctuation does not grow with n."""

import csv
import json

import numpy as np
import pytest

from spft_drake.cli import main
from spft_drake.experiments.pose_count import needed_pose_count, tour_order
from spft_drake.stations import load_scenario
from spft_drake.stations.stewart_station import nominal_geometry

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    out = tmp_path_factory.mktemp("pc") / "pose-count"
    code = main(["experiment", "pose-count", "--quick", "-o", str(out)])
    return code, out, json.loads((out / "summary.json").read_text())


def test_outputs_exist_and_parse(result):
    code, out, s = result
    assert code == 0
    for name in ("summary.json", "summary.md", "pose_count.png", "pool.csv", "fluctuation.csv"):
        assert (out / name).is_file(), name
    sc = s["scenario"]
    ns = [r["n"] for r in s["per_n"]]
    assert ns == list(range(sc["min_poses"], sc["max_poses"] + 1))
    with open(out / "fluctuation.csv", newline="") as f:
        assert sum(1 for _ in csv.DictReader(f)) == len(ns) * sc["draws"]
    with open(out / "pool.csv", newline="") as f:
        roles = [r["role"] for r in csv.DictReader(f)]
    assert roles.count("calibration") == sc["calibration_pool"] and roles.count("validation") == sc["validation_poses"]
    assert "Fig. 6" in (out / "summary.md").read_text()


def test_fluctuation_does_not_grow_with_n(result):
    _, _, s = result
    first = np.asarray(s["headline"]["median_3sigma_at_min_n"])
    last = np.asarray(s["headline"]["median_3sigma_at_max_n"])
    # Medians over the draws: more poses never make the compensation worse (beyond the draws' scatter).
    np.testing.assert_array_less(last, 1.1 * first)
    # The torques, which the barycenter sets, improve.
    assert last[3] < first[3] and last[4] < first[4]
    sc = s["scenario"]
    assert s["headline"]["needed_n"] is None or sc["min_poses"] <= s["headline"]["needed_n"] <= sc["max_poses"]


def test_plateau_is_noise_plus_legs_weight(result):
    """At the largest n the fluctuation is what the sample noise and the legs' weight (statics) leave."""
    _, _, s = result
    last = np.asarray(s["headline"]["median_3sigma_at_max_n"])
    floor = np.asarray(s["floors"]["combined_3sigma"])
    np.testing.assert_array_less(0.6 * floor, last)
    np.testing.assert_array_less(last, 1.6 * floor)


def test_needed_pose_count():
    ns = np.arange(3, 10)
    curve = 1.0 + 4.0 / ns**2  # within 10 % of its last value (1.049) from n = 6 (1.111; n = 5: 1.16)
    median = np.column_stack([curve] * 6)
    limit = 1.1 * curve[-1]
    expected = int(ns[np.flatnonzero(curve <= limit)[0]])
    assert needed_pose_count(ns, median, 0.1) == expected == 6
    # One component still falling keeps the answer larger.
    median[:, 5] = 1.0 + 40.0 / ns**2
    assert needed_pose_count(ns, median, 0.1) > 6
    assert needed_pose_count(ns, np.ones((ns.size, 6)), 0.1) == 3


def test_tour_order_is_a_permutation():
    geometry = nominal_geometry(load_scenario())
    poses = geometry.sample_workspace(30, np.random.default_rng(0))
    order = tour_order(geometry, poses, geometry.home_pose)
    assert sorted(order.tolist()) == list(range(30))
