"""ROS 2 bags in and out (spft_drake.rosbag): round trips against the CSV path, a ROS-style recorder's bag, bad input.

The independent reader is the MCAP project's own (``mcap`` + ``mcap_ros2``'s
decoder), not rosbags, which wrote the bags.
"""

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from pydrake.math import RollPitchYaw
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from spft_drake.cli import EXIT_INPUT_ERROR, EXIT_OK, main
from spft_drake.core.geometry import load_platform
from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.logio import iter_log, read_log, write_log
from spft_drake.logs import estimate_log, read_estimate_wrenches
from spft_drake.rosbag import (
    ESTIMATE_WRENCH_TOPIC,
    LEG_NAMES,
    LIMB_TOPIC,
    BagWriter,
    angles_of,
    quaternions,
    stamp_ns,
)

STORE = get_typestore(Stores.ROS2_HUMBLE)


@pytest.fixture(scope="module")
def geometry():
    return load_platform()


def _log(geometry, n=40, seed=3):
    """A limb log of random poses about home with forces, times on a whole-nanosecond grid."""
    rng = np.random.default_rng(seed)
    poses = geometry.home_pose + rng.uniform(-1, 1, (n, 6)) * np.r_[[5e-3] * 3, [0.01] * 3]
    t = np.arange(n) * 12_500_000 / 1e9  # whole ns: a stamp reads back as the same double
    return t, inverse_kinematics(geometry, poses), rng.normal(0.0, 200.0, (n, 6)), poses


def _mcap_messages(path, topic):
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        return [(m.log_time, d) for _, _, m, d in reader.iter_decoded_messages(topics=[topic])]


def test_the_quaternion_is_drakes_of_the_papers_angles():
    rng = np.random.default_rng(1)
    angles = rng.uniform(-1.5, 1.5, (20, 3))
    q = quaternions(angles)
    for a, (x, y, z, w) in zip(angles, q, strict=True):
        d = RollPitchYaw(a[2], a[1], a[0]).ToQuaternion()  # the paper's R = Rz(alpha) Ry(beta) Rx(gamma)
        np.testing.assert_allclose([x, y, z, w], [d.x(), d.y(), d.z(), d.w()], atol=1e-15)
    np.testing.assert_allclose(angles_of(q), angles, atol=1e-12)


def test_a_bag_reads_as_its_csv_twin_and_the_mcap_library_reads_the_same(geometry, tmp_path):
    t, lengths, forces, _ = _log(geometry)
    write_log(tmp_path / "log.csv", t, lengths, forces)
    with BagWriter(tmp_path / "bag") as bag:
        bag.joint_states(LIMB_TOPIC, t, lengths, forces)
    a, b = read_log(tmp_path / "log.csv"), read_log(tmp_path / "bag")
    np.testing.assert_array_equal(b.t, a.t)
    np.testing.assert_array_equal(b.lengths, a.lengths)
    np.testing.assert_array_equal(b.forces, a.forces)
    np.testing.assert_array_equal(b.rows, np.arange(1, t.size + 1))
    # Streamed in chunks like the other formats.
    assert [len(c) for c in iter_log(tmp_path / "bag", chunk_rows=16)] == [16, 16, 8]
    decoded = _mcap_messages(tmp_path / "bag" / "bag.mcap", LIMB_TOPIC)
    assert [ns for ns, _ in decoded] == stamp_ns(t).tolist()
    for k, (_, msg) in enumerate(decoded):
        assert msg.name == list(LEG_NAMES)
        assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == round(t[k] * 1e9)
        assert msg.position == lengths[k].tolist() and msg.effort == forces[k].tolist()


def test_estimate_to_mcap_holds_the_csv_estimate_and_precision_reads_it(geometry, tmp_path, capsys):
    t, lengths, forces, poses = _log(geometry)
    with BagWriter(tmp_path / "bag") as bag:
        bag.joint_states(LIMB_TOPIC, t, lengths, forces)
    write_log(tmp_path / "log.csv", t, lengths, forces)
    assert main(["estimate", str(tmp_path / "bag"), "-o", str(tmp_path / "est.mcap")]) == EXIT_OK
    assert main(["estimate", str(tmp_path / "log.csv"), "-o", str(tmp_path / "est.csv")]) == EXIT_OK
    expected = estimate_log(geometry, read_log(tmp_path / "log.csv"))
    np.testing.assert_allclose(expected.poses, poses, atol=1e-9)  # FK inverts IK
    wrenches = _mcap_messages(tmp_path / "est.mcap", ESTIMATE_WRENCH_TOPIC)
    got = np.array(
        [[m.wrench.force.x, m.wrench.force.y, m.wrench.force.z, *vars_(m.wrench.torque)] for _, m in wrenches]
    )
    np.testing.assert_array_equal(got, expected.wrenches)
    assert {m.header.frame_id for _, m in wrenches} == {"platform"}
    poses_bag = _mcap_messages(tmp_path / "est.mcap", "/spft/estimate/pose")
    q = np.array([[vars_(m.pose.position)[k] for k in range(3)] + quat_(m) for _, m in poses_bag])
    np.testing.assert_array_equal(q[:, :3], expected.poses[:, :3])
    np.testing.assert_allclose(angles_of(q[:, 3:]), expected.poses[:, 3:], atol=1e-12)
    from_bag, from_csv = read_estimate_wrenches(tmp_path / "est.mcap"), read_estimate_wrenches(tmp_path / "est.csv")
    np.testing.assert_array_equal(from_bag.wrenches, from_csv.wrenches)
    assert from_bag.status_counts == from_csv.status_counts
    w0 = list(map(str, from_csv.wrenches.mean(axis=0)))
    capsys.readouterr()
    assert main(["precision", str(tmp_path / "est.mcap"), "--expected", *w0, "--json"]) == EXIT_OK
    on_bag = capsys.readouterr().out
    assert main(["precision", str(tmp_path / "est.csv"), "--expected", *w0, "--json"]) == EXIT_OK
    assert capsys.readouterr().out == on_bag
    # Or straight from the limb readings, estimated on the way.
    assert main(["precision", str(tmp_path / "bag"), "--expected", *w0, "--json"]) == EXIT_OK
    assert capsys.readouterr().out == on_bag


def vars_(v):
    return [v.x, v.y, v.z]


def quat_(m):
    o = m.pose.orientation
    return [o.x, o.y, o.z, o.w]


def _recorder_bag(path, t, lengths, forces, *, names, storage=StoragePlugin.SQLITE3, effort_size=6, stamps=None):
    """A bag as ``ros2 bag record`` leaves it: its own topic names, sqlite3, other topics in between."""
    JS, H, T = (
        STORE.types[n] for n in ("sensor_msgs/msg/JointState", "std_msgs/msg/Header", "builtin_interfaces/msg/Time")
    )
    S = STORE.types["std_msgs/msg/String"]
    received = stamp_ns(t) + 250_000  # the recorder's clock: later than the stamp, and never back
    stamps = stamp_ns(t) if stamps is None else stamps
    with Writer(path, version=8, storage_plugin=storage) as w:
        joints = w.add_connection("/stewart/joint_states", "sensor_msgs/msg/JointState", typestore=STORE)
        chatter = w.add_connection("/rosout_text", "std_msgs/msg/String", typestore=STORE)
        for k, ns in enumerate(stamps):
            ns = int(ns)
            header = H(stamp=T(sec=ns // 10**9, nanosec=ns % 10**9), frame_id="")
            msg = JS(header, list(names), lengths[k].copy(), np.zeros(6), forces[k, :effort_size].copy())
            w.write(joints, int(received[k]), STORE.serialize_cdr(msg, "sensor_msgs/msg/JointState"))
            w.write(chatter, int(received[k]) + 1, STORE.serialize_cdr(S(data=f"tick {k}"), "std_msgs/msg/String"))


def test_a_ros_recorders_sqlite3_bag_is_read_with_topic_and_joints_by_name(geometry, tmp_path):
    t, lengths, forces, _ = _log(geometry)
    order = [3, 0, 5, 1, 4, 2]  # the recorder lists the joints in its own order
    names = [LEG_NAMES[i] for i in order]
    _recorder_bag(tmp_path / "rec", t, lengths[:, order], forces[:, order], names=names)
    log = read_log(tmp_path / "rec", topic="/stewart/joint_states")
    np.testing.assert_array_equal(log.lengths, lengths)
    np.testing.assert_array_equal(log.forces, forces)
    np.testing.assert_array_equal(log.t, stamp_ns(t) / 1e9)  # the header stamps, not the receive times
    write_log(tmp_path / "log.csv", t, lengths, forces)
    out_bag, out_csv = tmp_path / "bag.csv", tmp_path / "csv.csv"
    assert main(["estimate", str(tmp_path / "rec"), "--topic", "/stewart/joint_states", "-o", str(out_bag)]) == 0
    assert main(["estimate", str(tmp_path / "log.csv"), "-o", str(out_csv)]) == EXIT_OK
    assert out_bag.read_text() == out_csv.read_text()
    # Other names: the legs in the message's order.
    _recorder_bag(tmp_path / "other", t, lengths, forces, names=[f"stewart/limb{i}" for i in range(1, 7)])
    np.testing.assert_array_equal(read_log(tmp_path / "other", topic="/stewart/joint_states").lengths, lengths)


@pytest.mark.parametrize(
    "case, needle",
    [
        ("no_topic", "no topic '/stewart/joint_states'"),
        ("five_efforts", "message 1: 5 effort values for 6 joints"),
        ("unnamed", "message 1: joint names"),
        ("stamp_back", "message 7: stamp"),
        ("nan", "message 4: nan (leg_3) is not a finite number"),
    ],
)
def test_bad_bags_are_one_line_naming_file_topic_and_message_and_nothing_is_written(
    geometry, tmp_path, capsys, case, needle
):
    t, lengths, forces, _ = _log(geometry, n=10)
    names, effort_size, stamps = list(LEG_NAMES), 6, None
    if case == "five_efforts":
        effort_size = 5
    elif case == "unnamed":
        names[2] = ""
    elif case == "stamp_back":
        stamps = stamp_ns(t)
        stamps[6] = stamps[5] - 1
    elif case == "nan":
        forces[3, 2] = np.nan
    path = tmp_path / "rec"
    _recorder_bag(path, t, lengths, forces, names=names, effort_size=effort_size, stamps=stamps)
    topic = "/spft/limbs" if case == "no_topic" else "/stewart/joint_states"
    capsys.readouterr()
    out = tmp_path / "cal.yaml"
    code = main(["calibrate", str(path), "--topic", topic, "-o", str(out)])
    err = capsys.readouterr().err
    if case == "no_topic":
        needle = f"no topic '{topic}'"
    assert code == EXIT_INPUT_ERROR and not out.exists()
    assert len(err.strip().splitlines()) == 1 and str(path) in err and needle in err, err
    if case != "no_topic":
        assert "topic '/stewart/joint_states'" in err
    if case != "nan":  # estimate reads a NaN as a missing reading, as in every other format
        est = tmp_path / "est.mcap"
        assert main(["estimate", str(path), "--topic", topic, "-o", str(est)]) == EXIT_INPUT_ERROR
        assert not est.exists() and not list(tmp_path.glob(".est*"))
