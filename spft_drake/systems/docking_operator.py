"""A simulated operator who docks the component: leans on the handle along the insertion axis (simulation only).

SIMULATION ONLY: the operator watches the true pose (the station's
``platform_pose_true``) to know when the pins are seated, and pushes through
the station's simulation-only ``external_wrench`` input. Nothing in the
estimator, the docking law or the controller reads this system's ports.

The docking procedure: the component stands at the bushings' entry (where the
scenario's ``docking_operator`` puts it, misaligned); from ``start_time`` the
operator builds up a steady push along the insertion axis on the handle over
``ramp_time``, holds it (with a slow seeded tremor) while the platform feeds
the pins in, and lets go once the pins are ``seat_depth`` in.
"""

import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem
from scipy.spatial.transform import Rotation

from spft_drake.core.kinematics import rotation_matrix
from spft_drake.schema import integer, number
from spft_drake.systems.simulated_operator import EXTERNAL_WRENCH_SIZE

# Layout of the state group.
_TREMOR = slice(0, 3)  # tremor force, N, in B
_SEATED = 3  # 1.0 once the pins reached the seat depth
_RELEASE = 4  # the time they started letting go, s (NaN: not yet)
_STATE_SIZE = 5


@dataclass
class DockingOperatorConfig:
    """How the simulated operator docks, and where they bring the component first.

    Attributes:
        push_force: The steady push along the insertion axis, N.
        ramp_time: Time to build the push up (and to let go), s.
        tremor_force: Standard deviation of the tremor, N (each direction).
        tremor_time_constant: Time constant of the tremor's low-pass, s.
        standoff: Where docking starts: the pins' tips this far before the bushings' entries, m.
        lateral_misalignment: The component's offset across the insertion axis there, m.
        angular_misalignment: Its rotation about an axis across the insertion axis, rad.
        roll_misalignment: Its rotation about the insertion axis, rad.
        seed: Seed of the misalignment's directions and of the tremor.
        seat_tolerance: They let go once the pins are this close to the seat depth, m.
        period: Period of the operator's decision, s.
    """

    push_force: float = number(80.0, gt=0.0, le=1000.0, unit="N")
    ramp_time: float = number(0.3, gt=0.0, le=10.0, unit="s")
    tremor_force: float = number(1.0, ge=0.0, le=100.0, unit="N")
    tremor_time_constant: float = number(0.2, gt=0.0, le=10.0, unit="s")
    standoff: float = number(0.002, ge=0.0, le=0.1, unit="m")
    lateral_misalignment: float = number(0.002, ge=0.0, le=0.05, unit="m")
    angular_misalignment: float = number(0.0035, ge=0.0, le=0.2, unit="rad")
    roll_misalignment: float = number(0.0, ge=-0.2, le=0.2, unit="rad")
    seed: int = integer(1, ge=0, le=2**32 - 1)
    seat_tolerance: float = number(2.0e-4, gt=0.0, le=0.01, unit="m")
    period: float = number(0.005, gt=0.0, le=0.1, unit="s")


def docking_start_pose(fixture, home, config: DockingOperatorConfig) -> np.ndarray:
    """Where docking starts: the seated pose backed off along the axis, then misaligned (seeded directions).

    The lateral offset and the tilt are across the insertion axis, each in a direction drawn from
    ``config.seed``; the roll is about the axis. Both rotations turn the component about the pins'
    tips' centre, so that the lateral offset is what the pins see.
    """
    seat = fixture.seated_pose(home)
    R = rotation_matrix(seat[3:])
    a = R @ fixture.axis
    helper = np.array([0.0, 0.0, 1.0]) if abs(a[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    u = np.cross(helper, a)
    u /= np.linalg.norm(u)
    v = np.cross(a, u)
    rng = np.random.default_rng(config.seed)
    phi_lateral, phi_tilt = rng.uniform(0.0, 2.0 * math.pi, size=2)
    lateral = config.lateral_misalignment * (math.cos(phi_lateral) * u + math.sin(phi_lateral) * v)
    tilt_axis = math.cos(phi_tilt) * u + math.sin(phi_tilt) * v
    back = config.standoff + fixture.seat_depth
    rotvec = config.angular_misalignment * tilt_axis + config.roll_misalignment * a
    dR = Rotation.from_rotvec(rotvec).as_matrix()
    tips = np.asarray(fixture.pins, dtype=float) + fixture.pin_length * fixture.axis
    centre_P = tips.mean(axis=0)
    centre_seat = seat[:3] + R @ centre_P
    centre = centre_seat - back * a + lateral
    R_new = dR @ R
    origin = centre - R_new @ centre_P
    angles = Rotation.from_matrix(R_new).as_euler("ZYX")  # [alpha, beta, gamma]: R = Rz Ry Rx
    return np.concatenate([origin, angles])


class DockingOperator(LeafSystem):
    """Pushes the component along the insertion axis on the handle until the pins are seated.

    .. pydrake_system::

        name: simulated_operator
        input_ports:
        - platform_pose_true
        output_ports:
        - external_wrench
        - aligned

    ``external_wrench`` (9) is the station's input: the force (N, in B), no
    couple, at the handle point (m, in P). ``aligned`` (1) is 1.0 once the
    pins are seated and the operator has let go. Named ``simulated_operator``:
    it takes that operator's place in the diagram (``simulate`` waits on
    ``aligned``).
    """

    def __init__(self, config: DockingOperatorConfig, fixture, home, handle_point, *, start_time: float):
        super().__init__()
        self._config = config
        self._fixture = fixture
        self._home = np.asarray(home, dtype=float)
        self._handle = np.asarray(handle_point, dtype=float)
        self._start = float(start_time)
        self._period = float(config.period)
        self._decay = math.exp(-self._period / config.tremor_time_constant)
        # Stationary first-order noise of standard deviation tremor_force.
        self._kick = config.tremor_force * math.sqrt(1.0 - self._decay**2)
        self._pose_port = self.DeclareVectorInputPort("platform_pose_true", 6)
        initial = np.zeros(_STATE_SIZE)
        initial[_RELEASE] = math.nan
        self._state_index = self.DeclareDiscreteState(BasicVector(initial))
        self._wrench_index = self.DeclareDiscreteState(EXTERNAL_WRENCH_SIZE)
        self._aligned_index = self.DeclareDiscreteState(1)
        self.DeclareStateOutputPort("external_wrench", self._wrench_index)
        self.DeclareStateOutputPort("aligned", self._aligned_index)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._Update)
        self.set_name("simulated_operator")

    def _Update(self, context, discrete_state):
        t = context.get_time()
        s = context.get_discrete_state(self._state_index).get_value().copy()
        pose = self._pose_port.Eval(context)
        depth = self._fixture.insertion_depth(pose, self._home)
        if t >= self._start:
            # Drawn from (seed, sample number): the same tremor in every run of the scenario.
            kick = np.random.default_rng([self._config.seed, 1, round(t / self._period)]).standard_normal(3)
            s[_TREMOR] = self._decay * s[_TREMOR] + self._kick * kick
        if s[_SEATED] < 0.5 and depth >= self._fixture.seat_depth - self._config.seat_tolerance:
            s[_SEATED] = 1.0
            s[_RELEASE] = t
        ramp = self._config.ramp_time
        if t < self._start:
            level = 0.0
        elif s[_SEATED] > 0.5:
            level = max(0.0, 1.0 - (t - s[_RELEASE]) / ramp)
        else:
            level = min(1.0, (t - self._start) / ramp)
        a_B = rotation_matrix(pose[3:]) @ self._fixture.axis
        force = level * (self._config.push_force * a_B + s[_TREMOR])
        wrench = np.zeros(EXTERNAL_WRENCH_SIZE)
        wrench[0:3] = force
        wrench[6:9] = self._handle
        discrete_state.set_value(self._state_index, s)
        discrete_state.set_value(self._wrench_index, wrench)
        discrete_state.set_value(self._aligned_index, [float(s[_SEATED] > 0.5 and level == 0.0)])
