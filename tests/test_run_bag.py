"""A run's ROS 2 bag (alignment.run_bag) holds the samples of its CSV logs, read back by rosbags and by mcap itself."""

import json

import numpy as np
import pyarrow.csv as pacsv
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from spft_drake.alignment.run_bag import RUN_BAG
from spft_drake.cli import EXIT_OK, main
from spft_drake.core.wrench import wrench_about_point
from spft_drake.logio import read_log
from spft_drake.logs import POSE_COLUMNS, WRENCH_COLUMNS
from spft_drake.rosbag import LEG_NAMES, LIMB_TOPIC, angles_of, stamp_ns

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    from spft_drake.alignment.calibration_first import design_calibrated
    from spft_drake.alignment.resolved_run import load_alignment_scenario, resolve_run
    from spft_drake.alignment.simulate import simulate

    folder = tmp_path_factory.mktemp("run")
    scenario = design_calibrated(load_alignment_scenario(overrides="{max_alignment_time: 0.5}"), folder)
    simulate(scenario, output_dir=folder / "out", record=False, progress=None)
    return folder, resolve_run(scenario)


def _decoded(path):
    """topic -> [(log time, message)], and the channels, by the mcap library's own ROS 2 decoder."""
    out, channels = {}, {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, message, msg in reader.iter_decoded_messages():
            out.setdefault(channel.topic, []).append((message.log_time, msg))
            channels[channel.topic] = channel
    return out, channels


def _csv(path):
    return pacsv.read_csv(path, convert_options=pacsv.ConvertOptions(strings_can_be_null=False))


def _ns(msg):
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def _xyz(v):
    return [v.x, v.y, v.z]


def test_the_bag_holds_the_limb_and_loop_logs_samples(run):
    folder, resolved = run
    out = folder / "out"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["outputs"]["ros2_bag"] == str(out / RUN_BAG)
    limb = read_log(out / "limb_log.csv")
    # rosbags: the JointState topic as a limb log.
    bag = read_log(out / RUN_BAG)
    np.testing.assert_array_equal(bag.lengths, limb.lengths)
    np.testing.assert_array_equal(bag.forces, limb.forces)
    np.testing.assert_array_equal(stamp_ns(bag.t), stamp_ns(limb.t))
    # mcap, separately.
    topics, channels = _decoded(out / RUN_BAG / f"{RUN_BAG}.mcap")
    joints = [m for _, m in topics[LIMB_TOPIC]]
    assert [_ns(m) for m in joints] == stamp_ns(limb.t).tolist()
    assert {tuple(m.name) for m in joints} == {LEG_NAMES}
    np.testing.assert_array_equal([m.position for m in joints], limb.lengths)
    np.testing.assert_array_equal([m.effort for m in joints], limb.forces)
    loop = _csv(out / "loop_log.csv")
    t = stamp_ns(loop.column("t").to_numpy()).tolist()

    def wrenches(topic):
        assert [_ns(m) for _, m in topics[topic]] == t
        return np.array([_xyz(m.wrench.force) + _xyz(m.wrench.torque) for _, m in topics[topic]])

    def columns(names):
        return np.column_stack([loop.column(n).to_numpy() for n in names])

    np.testing.assert_array_equal(wrenches("/spft/wrench"), columns(WRENCH_COLUMNS))
    dynamic = columns([f"dynamic_{n}" for n in WRENCH_COLUMNS])
    np.testing.assert_array_equal(wrenches("/spft/wrench/dynamic"), dynamic)
    # About the operator point: the same force, the moment less p x F (closed form).
    p = resolved.operator_point
    np.testing.assert_allclose(wrenches("/spft/wrench/operator"), wrench_about_point(dynamic, p), atol=1e-12)
    assert topics["/spft/wrench/operator"][0][1].header.frame_id == "operator_point"
    (static,) = topics["/tf_static"]
    link = static[1].transforms[0]
    assert (link.header.frame_id, link.child_frame_id) == ("platform", "operator_point")
    np.testing.assert_array_equal(_xyz(link.transform.translation), p)
    for topic, prefix in (("/spft/pose", ""), ("/spft/pose/setpoint", "setpoint_")):
        msgs = [m for _, m in topics[topic]]
        assert [_ns(m) for m in msgs] == t and msgs[0].header.frame_id == "base"
        q = columns([prefix + n for n in POSE_COLUMNS])
        np.testing.assert_array_equal([_xyz(m.pose.position) for m in msgs], q[:, :3])
        o = np.array(
            [[m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w] for m in msgs]
        )
        np.testing.assert_allclose(angles_of(o), q[:, 3:], atol=1e-12)
    fk = [m.status[0].message for _, m in topics["/spft/fk/status"]]
    assert fk == loop.column("status").to_pylist()
    frames = {(tr.header.frame_id, tr.child_frame_id) for _, m in topics["/tf"] for tr in m.transforms}
    assert frames == {("base", "platform"), ("base", "platform_true")}
    assert {"/spft/intention", "/spft/controller/status", "/spft/wrench/true", "/spft/pose/true"} <= set(topics)
    # What a ROS 2 subscriber (rviz, Foxglove's bridge) takes by default: reliable, volatile; /tf_static latched.
    qos = {topic: yaml.safe_load(channels[topic].metadata["offered_qos_profiles"])[0] for topic in channels}
    assert (qos["/spft/wrench"]["reliability"], qos["/spft/wrench"]["durability"]) == ("reliable", "volatile")
    assert qos["/tf_static"]["durability"] == "transient_local"
    # Every message is logged at its stamp, in order.
    for topic, msgs in topics.items():
        if topic != "/tf_static":
            assert [ns for ns, _ in msgs] == sorted(ns for ns, _ in msgs)


def test_estimate_of_the_bag_is_estimate_of_the_limb_log(run, tmp_path):
    folder, _ = run
    out = folder / "out"
    cal = str(folder / "calibration.yaml")
    args = ["--calibration", cal, "-o"]
    assert main(["estimate", str(out / RUN_BAG), *args, str(tmp_path / "bag.csv")]) == EXIT_OK
    assert main(["estimate", str(out / "limb_log.csv"), *args, str(tmp_path / "csv.csv")]) == EXIT_OK
    a, b = _csv(tmp_path / "csv.csv"), _csv(tmp_path / "bag.csv")
    # The bag has no phase / pose_id columns; every estimate column is the same, t to the nanosecond of its stamp.
    assert a.column_names[: b.num_columns] == b.column_names
    for name in b.column_names[1:]:
        assert a.column(name).to_pylist() == b.column(name).to_pylist(), name
    ta, tb = a.column("t").to_numpy(), b.column("t").to_numpy()
    np.testing.assert_array_equal(stamp_ns(ta), stamp_ns(tb))
    assert np.abs(ta - tb).max() <= 2e-16 * max(ta.max(), 1.0)
