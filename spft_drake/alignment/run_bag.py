"""A run as a ROS 2 bag (``ros2_bag/``, MCAP storage): what ``ros2 bag``, Foxglove, PlotJuggler and rviz open.

Written beside the CSV logs by every run (``spft simulate``, ``--hardware``,
``--interactive``), from the same samples: the limb log's and the loggers'
(``LOGGED_SIGNALS``), each message stamped with its sample's time (the
simulation's, or on hardware the machine's ``utime`` for the limbs). The
topics (those whose signal the run did not log are left out):

=============================  ====================================  ==========================================
topic                          type                                  what
=============================  ====================================  ==========================================
``/spft/limbs``                sensor_msgs/msg/JointState            leg_1..leg_6: position = length (m),
                                                                     effort = force (N); ``limb_log.csv``
``/spft/wrench``               geometry_msgs/msg/WrenchStamped       gravity-compensated wrench at o1, frame
                                                                     ``platform`` (P): ``loop_log`` Fx..Mz
``/spft/wrench/dynamic``       geometry_msgs/msg/WrenchStamped       after the dynamic compensation (what the
                                                                     intention reads): ``loop_log`` dynamic_*
``/spft/wrench/operator``      geometry_msgs/msg/WrenchStamped       the same about the operator point, frame
                                                                     ``operator_point``
``/spft/wrench/true``          geometry_msgs/msg/WrenchStamped       the true external wrench (simulation)
``/spft/pose``                 geometry_msgs/msg/PoseStamped         FK pose of P in B (frame ``base``)
``/spft/pose/true``            geometry_msgs/msg/PoseStamped         the true pose (simulation)
``/spft/pose/setpoint``        geometry_msgs/msg/PoseStamped         the controller's set-point
``/tf``, ``/tf_static``        tf2_msgs/msg/TFMessage                base -> platform (estimated), base ->
                                                                     platform_true, platform -> operator_point
``/spft/intention``            geometry_msgs/msg/TwistStamped        the intention, frame ``platform``: linear =
                                                                     |F| along its direction (N) when
                                                                     translating, angular = |M| (N·m) when
                                                                     rotating, zero when idle
``/spft/controller/status``    diagnostic_msgs/msg/DiagnosticArray   the controller's flags (ERROR: protective
                                                                     stop; WARN: a limit holds it)
``/spft/fk/status``            diagnostic_msgs/msg/DiagnosticArray   FK status, iterations, residual
=============================  ====================================  ==========================================
"""

from pathlib import Path

import numpy as np

from spft_drake.core.kinematics import FkStatus
from spft_drake.core.wrench import wrench_about_point
from spft_drake.rosbag import BASE_FRAME, LIMB_TOPIC, PLATFORM_FRAME, BagWriter
from spft_drake.systems.alignment_controller import (
    CONTROLLER_STATUS_HELD,
    CONTROLLER_STATUS_HOLDING_FOR_FK,
    CONTROLLER_STATUS_MOVING,
    CONTROLLER_STATUS_PROTECTIVE_STOP,
    CONTROLLER_STATUS_SPEED_LIMITED,
    CONTROLLER_STATUS_STROKE_LIMIT,
    CONTROLLER_STATUS_WORKSPACE_LIMIT,
)
from spft_drake.systems.forward_kinematics import (
    FK_STATUS_CODE,
    FK_STATUS_FROM_CODE,
    FK_STATUS_ITERATIONS,
    FK_STATUS_RESIDUAL,
)
from spft_drake.systems.intention_recognition import INTENTION_DIRECTION, INTENTION_MAGNITUDE, INTENTION_MOTION

#: The bag folder's name in a run's output folder.
RUN_BAG = "ros2_bag"
OPERATOR_FRAME = "operator_point"
TRUE_PLATFORM_FRAME = "platform_true"
#: The controller's flags, in ``controller_status`` order.
CONTROLLER_FLAGS = {
    "moving": CONTROLLER_STATUS_MOVING,
    "speed_limited": CONTROLLER_STATUS_SPEED_LIMITED,
    "workspace_limit": CONTROLLER_STATUS_WORKSPACE_LIMIT,
    "stroke_limit": CONTROLLER_STATUS_STROKE_LIMIT,
    "holding_for_fk": CONTROLLER_STATUS_HOLDING_FOR_FK,
    "held": CONTROLLER_STATUS_HELD,
    "protective_stop": CONTROLLER_STATUS_PROTECTIVE_STOP,
}
_LIMITS = ("speed_limited", "workspace_limit", "stroke_limit", "holding_for_fk", "held")


def write_run_bag(path: Path, limbs, logs: dict, operator_point) -> Path:
    """Write a run's bag (see the module docstring), atomically.

    Args:
        path: The bag folder (``RUN_BAG`` in the output folder).
        limbs: The limb log's samples: ``run_logs.limb_log_columns`` or a
            ``logio.LimbLog`` (t (n,), lengths (n, 6), forces (n, 6)).
        logs: ``simulation.logged_signals``: name -> (times, values).
        operator_point: Where the intention judges the push, in P (m).
    """
    with BagWriter(path) as bag:
        if isinstance(limbs, dict):
            bag.joint_states(LIMB_TOPIC, limbs["t"], limbs["lengths"], limbs["forces"])
        else:
            bag.joint_states(LIMB_TOPIC, limbs.t, limbs.lengths, limbs.forces)
        _wrenches(bag, logs, np.asarray(operator_point, dtype=float))
        for name, topic, child in (
            ("pose_estimated", "/spft/pose", PLATFORM_FRAME),
            ("pose_true", "/spft/pose/true", TRUE_PLATFORM_FRAME),
            ("pose_setpoint", "/spft/pose/setpoint", None),
        ):
            if name in logs:
                bag.poses(topic, *logs[name])
                if child is not None:
                    bag.transforms(*logs[name], child, BASE_FRAME)
        bag.transforms([0.0], np.r_[operator_point, 0.0, 0.0, 0.0], OPERATOR_FRAME, PLATFORM_FRAME, static=True)
        if "intention" in logs:
            ti, intention = logs["intention"]
            motion = intention[:, INTENTION_MOTION].round()
            push = intention[:, INTENTION_DIRECTION] * intention[:, INTENTION_MAGNITUDE, None]
            bag.twists("/spft/intention", ti, push * (motion == 1)[:, None], push * (motion == 2)[:, None])
        if "controller_status" in logs:
            _controller_status(bag, *logs["controller_status"])
        if "fk_status" in logs:
            tf, fk = logs["fk_status"]
            status = [FK_STATUS_FROM_CODE.get(int(c), FkStatus.NONFINITE).value for c in fk[:, FK_STATUS_CODE]]
            levels = [
                0 if s == FkStatus.OK.value else 1 if s == FkStatus.OUTSIDE_WORKSPACE.value else 2 for s in status
            ]
            values = {"iterations": fk[:, FK_STATUS_ITERATIONS].astype(int), "residual_m": fk[:, FK_STATUS_RESIDUAL]}
            bag.diagnostics("/spft/fk/status", tf, "spft/forward_kinematics", levels, status, values)
    return path


def _wrenches(bag: BagWriter, logs: dict, operator_point) -> None:
    for name, topic in (
        ("wrench_gravity_compensated", "/spft/wrench"),
        ("wrench_estimated", "/spft/wrench/dynamic"),
        ("wrench_true", "/spft/wrench/true"),
    ):
        if name in logs:
            bag.wrenches(topic, *logs[name])
    if "wrench_estimated" in logs:
        t, w = logs["wrench_estimated"]
        bag.wrenches("/spft/wrench/operator", t, wrench_about_point(w, operator_point), OPERATOR_FRAME)


def _controller_status(bag: BagWriter, t, status) -> None:
    on = {name: status[:, k] > 0.5 for name, k in CONTROLLER_FLAGS.items()}
    n = t.size
    levels = np.where(on["protective_stop"], 2, np.where(np.any([on[k] for k in _LIMITS], axis=0), 1, 0))
    messages = [", ".join(name for name in CONTROLLER_FLAGS if on[name][k]) or "idle" for k in range(n)]
    values = {name: flags.astype(int) for name, flags in on.items()}
    bag.diagnostics("/spft/controller/status", t, "spft/alignment_controller", levels, messages, values)
