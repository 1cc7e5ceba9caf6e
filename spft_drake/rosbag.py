"""ROS 2 bags (rosbag2) in and out, without ROS: the limb readings and the estimates as standard messages.

Written with ``rosbags`` (MCAP storage, the default of ``ros2 bag`` since
Iron); read with it from a bag folder (``metadata.yaml`` + MCAP or sqlite3
files), or from one ``.mcap`` file with the ``mcap`` library (what Foxglove
and ``ros2 bag record`` write). The messages:

- ``sensor_msgs/msg/JointState`` on ``LIMB_TOPIC``: the six legs as prismatic
  joints ``leg_1..leg_6`` (the multibody model's joint names), ``position`` =
  limb length (m), ``effort`` = axial limb force (N, tension positive),
  ``velocity`` empty;
- ``geometry_msgs/msg/WrenchStamped``: [F; M] in frame ``PLATFORM_FRAME`` (P,
  origin o1), or about another point in a frame of its own;
- ``geometry_msgs/msg/PoseStamped`` and ``tf2_msgs/msg/TFMessage``: P in B
  (``BASE_FRAME``), the orientation as the quaternion of ``R = Rz(alpha)
  Ry(beta) Rx(gamma)``;
- ``geometry_msgs/msg/TwistStamped`` and ``diagnostic_msgs/msg/DiagnosticArray``
  for whatever else a writer has (``spft_drake.alignment.run_bag``).

Header stamps are the sample times, in integer nanoseconds (``stamp_ns``);
each message is logged at its stamp (a JointState at the latest stamp so
far), and a bag holds its messages in the order they were logged. Message indices in errors count from 1
along the topic.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from spft_drake.errors import SpftInputError

#: The limb readings' topic: what runs write and ``--topic`` defaults to.
LIMB_TOPIC = "/spft/limbs"
#: ``spft estimate -o OUT.mcap``'s topics.
ESTIMATE_WRENCH_TOPIC = "/spft/estimate/wrench"
ESTIMATE_POSE_TOPIC = "/spft/estimate/pose"
ESTIMATE_STATUS_TOPIC = "/spft/estimate/status"
#: Joint names of the legs, as ``multibody.sdf_model.prismatic_joint`` names them.
LEG_NAMES = tuple(f"leg_{i}" for i in range(1, 7))
BASE_FRAME = "base"
PLATFORM_FRAME = "platform"
JOINT_STATE = "sensor_msgs/msg/JointState"
_WHAT = f"a {JOINT_STATE} of the six legs (position: length, m; effort: force, N)"


def _typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


def stamp_ns(t) -> np.ndarray:
    """Times (s) as integer nanoseconds, rounded; ``ns / 1e9`` gives back a time that is a whole ns."""
    return np.rint(np.asarray(t, dtype=float) * 1e9).astype(np.int64)


def quaternions(angles) -> np.ndarray:
    """(n, 4) [x, y, z, w] of R = Rz(alpha) Ry(beta) Rx(gamma) for (n, 3) [alpha, beta, gamma]."""
    a = np.asarray(angles, dtype=float).reshape(-1, 3) / 2.0
    ca, sa, cb, sb, cc, sc = (
        np.cos(a[:, 0]),
        np.sin(a[:, 0]),
        np.cos(a[:, 1]),
        np.sin(a[:, 1]),
        np.cos(a[:, 2]),
        np.sin(a[:, 2]),
    )
    return np.column_stack(
        [
            cb * ca * sc - sb * sa * cc,
            sb * ca * cc + cb * sa * sc,
            cb * sa * cc - sb * ca * sc,
            cb * ca * cc + sb * sa * sc,
        ]
    )


def angles_of(quaternions_xyzw) -> np.ndarray:
    """(n, 3) [alpha, beta, gamma] of (n, 4) [x, y, z, w] quaternions (inverse of ``quaternions``)."""
    x, y, z, w = np.asarray(quaternions_xyzw, dtype=float).reshape(-1, 4).T
    alpha = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    beta = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    gamma = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    return np.column_stack([alpha, beta, gamma])


# --------------------------------------------------------------------------- writing


class BagWriter:
    """A rosbag2 (MCAP storage) written whole: to a bag folder, or to one ``.mcap`` file by the name.

    Messages are gathered, then written in stamp order by ``flush`` (each
    call's batch) or ``close`` into a temporary folder beside the output,
    which ``close`` renames into place; an exception in a ``with`` block (or
    ``abort``) leaves any existing output as it was.
    """

    def __init__(self, path):
        self.path = Path(path)
        self.store = _typestore()
        self._types = self.store.types
        self._topics: dict[str, tuple[str, bool]] = {}
        self._messages: list[tuple[int, int, str, object]] = []
        self._connections: dict = {}
        self._writer = None

    def _add(self, topic: str, msgtype: str, ns: int, msg, *, latched: bool = False) -> None:
        known = self._topics.setdefault(topic, (msgtype, latched))
        if known[0] != msgtype:
            raise ValueError(f"topic {topic} has type {known[0]}, not {msgtype}")
        self._messages.append((int(ns), len(self._messages), topic, msg))

    def _header(self, ns: int, frame: str):
        T, H = self._types["builtin_interfaces/msg/Time"], self._types["std_msgs/msg/Header"]
        return H(stamp=T(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000)), frame_id=frame)

    def joint_states(self, topic: str, t, lengths, forces, names=LEG_NAMES) -> None:
        """One JointState per sample: position = lengths (m), effort = forces (N), stamped ``t`` (s).

        Logged at the latest stamp so far: a clock that goes back keeps its
        stamps, and its messages their order (as a recorder logs them on arrival).
        """
        JS = self._types[JOINT_STATE]
        empty = np.empty(0)
        lengths, forces = np.asarray(lengths, dtype=float), np.asarray(forces, dtype=float)
        stamps = stamp_ns(t)
        logged = np.maximum.accumulate(stamps) if stamps.size else stamps
        for k, ns in enumerate(stamps):
            msg = JS(self._header(ns, ""), list(names), lengths[k].copy(), empty, forces[k].copy())
            self._add(topic, JOINT_STATE, logged[k], msg)

    def wrenches(self, topic: str, t, wrenches, frame: str = PLATFORM_FRAME) -> None:
        """One WrenchStamped per sample of (n, 6) [F; M] (N, N·m) in ``frame``."""
        V, W, WS = (self._types[f"geometry_msgs/msg/{n}"] for n in ("Vector3", "Wrench", "WrenchStamped"))
        values = np.asarray(wrenches, dtype=float)
        for k, ns in enumerate(stamp_ns(t)):
            w = values[k].tolist()
            msg = WS(self._header(ns, frame), W(force=V(*w[:3]), torque=V(*w[3:])))
            self._add(topic, "geometry_msgs/msg/WrenchStamped", ns, msg)

    def twists(self, topic: str, t, linear, angular, frame: str = PLATFORM_FRAME) -> None:
        """One TwistStamped per sample of (n, 3) linear and angular parts."""
        V, Tw, TS = (self._types[f"geometry_msgs/msg/{n}"] for n in ("Vector3", "Twist", "TwistStamped"))
        linear, angular = np.asarray(linear, dtype=float), np.asarray(angular, dtype=float)
        for k, ns in enumerate(stamp_ns(t)):
            msg = TS(self._header(ns, frame), Tw(linear=V(*linear[k].tolist()), angular=V(*angular[k].tolist())))
            self._add(topic, "geometry_msgs/msg/TwistStamped", ns, msg)

    def _pose(self, q):
        P, Pt, Q = (self._types[f"geometry_msgs/msg/{n}"] for n in ("Pose", "Point", "Quaternion"))
        x, y, z, w = quaternions(q[3:])[0].tolist()
        return P(position=Pt(*q[:3].tolist()), orientation=Q(x=x, y=y, z=z, w=w))

    def poses(self, topic: str, t, poses, frame: str = BASE_FRAME) -> None:
        """One PoseStamped per sample of (n, 6) [x, y, z, alpha, beta, gamma] (m, rad), in ``frame``."""
        PS = self._types["geometry_msgs/msg/PoseStamped"]
        values = np.asarray(poses, dtype=float)
        for k, ns in enumerate(stamp_ns(t)):
            self._add(topic, "geometry_msgs/msg/PoseStamped", ns, PS(self._header(ns, frame), self._pose(values[k])))

    def transforms(self, t, poses, child: str, parent: str = BASE_FRAME, *, static: bool = False) -> None:
        """``child`` in ``parent`` as TFMessages on /tf (or /tf_static, latched), one per sample."""
        T, TS, V, Q = (
            self._types[f"geometry_msgs/msg/{n}"] for n in ("Transform", "TransformStamped", "Vector3", "Quaternion")
        )
        TF = self._types["tf2_msgs/msg/TFMessage"]
        values = np.asarray(poses, dtype=float).reshape(-1, 6)
        for k, ns in enumerate(stamp_ns(t)):
            x, y, z, w = quaternions(values[k, 3:])[0].tolist()
            transform = T(translation=V(*values[k, :3].tolist()), rotation=Q(x=x, y=y, z=z, w=w))
            msg = TF(transforms=[TS(self._header(ns, parent), child, transform)])
            topic = "/tf_static" if static else "/tf"
            self._add(topic, "tf2_msgs/msg/TFMessage", ns, msg, latched=static)

    def diagnostics(self, topic: str, t, name: str, levels, messages, values: dict) -> None:
        """One DiagnosticArray per sample with one status: ``name``, level (0 ok, 1 warn, 2 error), text, values."""
        DA, DS, KV = (
            self._types[f"diagnostic_msgs/msg/{n}"] for n in ("DiagnosticArray", "DiagnosticStatus", "KeyValue")
        )
        columns = {key: list(v) for key, v in values.items()}
        for k, ns in enumerate(stamp_ns(t)):
            pairs = [KV(key=key, value=str(v[k])) for key, v in columns.items()]
            status = DS(level=int(levels[k]), name=name, message=str(messages[k]), hardware_id="spft", values=pairs)
            self._add(topic, "diagnostic_msgs/msg/DiagnosticArray", ns, DA(self._header(ns, ""), [status]))

    def _qos(self, latched: bool):
        from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

        # What a ROS 2 publisher offers by default (reliable, volatile, keep last 10); /tf_static: latched.
        durability = QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE
        zero = QosTime(0, 0)
        return Qos(
            QosHistory.KEEP_LAST, 1 if latched else 10, QosReliability.RELIABLE, durability, zero, zero,
            QosLiveliness.AUTOMATIC, zero, False,
        )  # fmt: skip

    def flush(self) -> None:
        """Write what was gathered so far, in stamp order (a stream calls this after each chunk)."""
        if self._writer is None:
            from rosbags.rosbag2 import StoragePlugin, Writer

            try:
                self._tmp = Path(tempfile.mkdtemp(prefix=f".{self.path.name}.", dir=self.path.parent))
            except OSError as e:
                raise SpftInputError(f"cannot write bag: {e.strerror}", path=self.path)
            self._bag = self._tmp / ("bag" if self.path.suffix == ".mcap" else self.path.name)
            self._writer = Writer(self._bag, version=9, storage_plugin=StoragePlugin.MCAP)
            self._writer.open()
        for topic, (msgtype, latched) in self._topics.items():
            if topic not in self._connections:
                self._connections[topic] = self._writer.add_connection(
                    topic, msgtype, typestore=self.store, offered_qos_profiles=[self._qos(latched)]
                )
        messages, self._messages = self._messages, []
        for ns, _, topic, msg in sorted(messages, key=lambda m: (m[0], m[1])):
            msgtype = self._topics[topic][0]
            self._writer.write(self._connections[topic], ns, self.store.serialize_cdr(msg, msgtype))

    def close(self) -> Path:
        """Write the bag and move it into place; returns its path."""
        try:
            self.flush()
            self._writer.close()
            if self.path.suffix == ".mcap":
                os.replace(self._bag / "bag.mcap", self.path)
            else:
                _replace_folder(self._bag, self.path, self._tmp)
        except OSError as e:
            self.abort()
            raise SpftInputError(f"cannot write bag: {e.strerror or e}", path=self.path)
        shutil.rmtree(self._tmp, ignore_errors=True)
        return self.path

    def abort(self) -> None:
        """Drop the bag; an existing output stays as it was."""
        self._messages.clear()
        if self._writer is not None:
            try:
                self._writer.close()
            finally:
                shutil.rmtree(self._tmp, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, kind, value, tb):
        if kind is None:
            self.close()
        else:
            self.abort()
        return False


def _replace_folder(new: Path, target: Path, scratch: Path) -> None:
    """Put folder ``new`` at ``target``; an existing one is moved into ``scratch`` (removed with it)."""
    if target.is_dir():
        os.replace(target, scratch / "old")
    elif target.exists():
        raise SpftInputError("exists and is not a bag folder; not replaced", path=target)
    os.replace(new, target)


def remove_bag(path) -> None:
    """Remove a bag folder or file (tests and reruns)."""
    path = Path(path)
    if path.is_dir():
        shutil.rmtree(path)
    elif path.exists():
        path.unlink()


# --------------------------------------------------------------------------- reading


def is_bag(path) -> bool:
    """A bag folder (``metadata.yaml``), or an ``.mcap`` / ``.db3`` file."""
    path = Path(path)
    return path.suffix.lower() in (".mcap", ".db3") or (path / "metadata.yaml").is_file()


def _bag_folder(path: Path) -> Path | None:
    """The rosbag2 folder to read: ``path`` itself, or the folder a storage file lies in; None for a lone .mcap."""
    if (path / "metadata.yaml").is_file():
        return path
    if path.is_file() and (path.parent / "metadata.yaml").is_file():
        return path.parent
    return None


def topic_messages(path, topic: str, msgtypes=None) -> Iterator[tuple[int, str, object]]:
    """(1-based index, message type, decoded message) of every message on ``topic``, in the bag's order.

    Raises:
        SpftInputError: the bag cannot be read, has no such topic, or its type is not one of ``msgtypes``.
    """
    path = Path(path)
    if not path.exists():
        raise SpftInputError("no such file or bag folder", path=path)
    folder = _bag_folder(path)
    if folder is None and path.suffix.lower() != ".mcap":
        raise SpftInputError("an sqlite3 bag file needs its folder's metadata.yaml beside it", path=path)
    store = _typestore()
    source = _folder_messages(folder, topic, store) if folder is not None else _mcap_messages(path, topic, store)
    found, topics = next(source)
    if found is None or (msgtypes is not None and found not in msgtypes):
        source.close()
        listed = ", ".join(f"{t} ({m})" for t, m in sorted(topics.items())) or "none"
        wanted = " or ".join(msgtypes) if msgtypes else "messages"
        what = f"no topic {topic!r}" if found is None else f"topic {topic!r} has type {found}"
        raise SpftInputError(f"{what}; expected {wanted}; the bag has: {listed}", path=path, field="--topic")
    return source


def _folder_messages(folder: Path, topic: str, store):
    from rosbags.rosbag2 import Reader

    try:
        reader = Reader(folder)
        reader.open()
    except Exception as e:  # rosbags raises ReaderError, and others from a damaged file
        raise SpftInputError(f"not a readable rosbag2 ({' '.join(str(e).split())})", path=folder)
    try:
        topics = {c.topic: c.msgtype for c in reader.connections}
        connections = [c for c in reader.connections if c.topic == topic]
        yield (connections[0].msgtype if connections else None), topics
        k = 0
        try:
            for connection, _, raw in reader.messages(connections=connections):
                k += 1
                yield k, connection.msgtype, store.deserialize_cdr(raw, connection.msgtype)
        except Exception as e:
            raise SpftInputError(f"topic {topic!r}: bag unreadable after message {k} ({e})", path=folder)
    finally:
        reader.close()


def _mcap_messages(path: Path, topic: str, store):
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    try:
        f = open(path, "rb")  # noqa: SIM115 (closed below)
    except OSError as e:
        raise SpftInputError(f"cannot read file: {e.strerror}", path=path)
    with f:
        try:
            reader = make_reader(f)
            summary = reader.get_summary()
        except (McapError, ValueError, EOFError) as e:
            raise SpftInputError(f"not a readable MCAP file ({e})", path=path)
        schemas = summary.schemas if summary is not None else {}
        channels = summary.channels.values() if summary is not None else []
        topics = {c.topic: schemas[c.schema_id].name for c in channels if c.schema_id in schemas}
        yield topics.get(topic), topics
        k = 0
        try:
            for schema, _, message in reader.iter_messages(topics=[topic]):
                k += 1
                yield k, schema.name, store.deserialize_cdr(message.data, schema.name)
        except Exception as e:
            raise SpftInputError(f"topic {topic!r}: MCAP file unreadable after message {k} ({e})", path=path)


def has_topic(path, topic: str) -> bool:
    """Whether a bag has ``topic`` (False for anything that is not a readable bag)."""
    try:
        source = topic_messages(path, topic)
    except SpftInputError:
        return False
    source.close()
    return True


def stamp_of(msg) -> int:
    """A message's header stamp in ns."""
    return int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)


class JointStates:
    """The rows of a JointState topic of six legs, checked one message at a time (``iter_joint_states``)."""

    def __init__(self, path, topic: str, allow_nonfinite: bool):
        self.path, self.topic, self.allow_nonfinite = str(path), topic, allow_nonfinite
        self._order = None
        self._names = None
        self._last = None

    def _fail(self, k: int, text: str, field: str | None = None):
        raise SpftInputError(f"topic {self.topic!r}, message {k}: {text}", path=self.path, field=field)

    def _order_of(self, k: int, names) -> list[int]:
        names = list(names)
        if names != self._names:
            if self._names is not None:
                self._fail(k, f"joint names {names} differ from message 1's {self._names}", "name")
            if len(names) != 6 or any(not n.strip() for n in names) or len(set(names)) != 6:
                self._fail(k, f"joint names {names}; expected six distinct, non-empty names: {_WHAT}", "name")
            self._names = names
            # The legs by name when they are this project's; otherwise in the message's order.
            self._order = [names.index(n) for n in LEG_NAMES] if set(names) == set(LEG_NAMES) else list(range(6))
        return self._order

    def row(self, k: int, msg) -> tuple[int, np.ndarray, np.ndarray]:
        order = self._order_of(k, msg.name)
        lengths, forces = np.asarray(msg.position, dtype=float), np.asarray(msg.effort, dtype=float)
        for field, values in (("position", lengths), ("effort", forces)):
            if values.shape != (6,):
                self._fail(k, f"{values.size} {field} values for 6 joints; expected {_WHAT}", field)
            bad = np.flatnonzero(~np.isfinite(values))
            if bad.size and not self.allow_nonfinite:
                j = int(bad[0])
                self._fail(k, f"{float(values[j])!r} ({self._names[j]}) is not a finite number", f"{field}[{j}]")
        ns = stamp_of(msg)
        if self._last is not None and ns < self._last:
            self._fail(k, f"stamp {ns} ns goes back from the previous message's {self._last} ns", "header.stamp")
        self._last = ns
        return ns, lengths[order], forces[order]


def iter_joint_states(path, *, topic: str = LIMB_TOPIC, allow_nonfinite: bool = False, chunk_rows: int = 65536):
    """Chunks (t (n,) s, lengths (n, 6) m, forces (n, 6) N, message indices (n,)) of a bag's JointState topic.

    ``t`` is the header stamp. Joints named ``leg_1..leg_6`` are put in leg
    order by name; six other names are taken in the order of the message.

    Raises:
        SpftInputError: naming file, topic and message index: no such topic,
            not six named joints, a stamp going back, a NaN or inf reading
            (unless ``allow_nonfinite``: then a missing reading), no messages.
    """
    rows = JointStates(path, topic, allow_nonfinite)
    chunk: list = []
    for k, _, msg in topic_messages(path, topic, (JOINT_STATE,)):
        chunk.append((k, *rows.row(k, msg)))
        if len(chunk) >= chunk_rows:
            yield _joint_chunk(chunk)
            chunk = []
    if chunk:
        yield _joint_chunk(chunk)
    elif rows._last is None:
        raise SpftInputError(f"topic {topic!r} has no messages; expected {_WHAT}", path=path, field="--topic")


def _joint_chunk(chunk):
    index = np.array([c[0] for c in chunk], dtype=np.int64)
    ns = np.array([c[1] for c in chunk], dtype=np.int64)
    lengths = np.array([c[2] for c in chunk], dtype=float).reshape(-1, 6)
    forces = np.array([c[3] for c in chunk], dtype=float).reshape(-1, 6)
    return ns / 1e9, lengths, forces, index
