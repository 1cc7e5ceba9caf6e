"""True limb lengths, load-cell forces and platform pose, read off the plant."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, LeafSystem

from spft_drake.multibody.plant import StewartModel, pose_from_rotation


class StewartPlantReadout(LeafSystem):
    """What ideal sensors on the platform would read, from the plant's outputs.

    - Limb length l_i: the prismatic coordinate (the model makes it the
      distance between joint centres).
    - Limb force f_i (tension positive): the axial force between rod tip and
      platform, where the load cell sits. From Newton's law for the rod along
      its axis: ``f_i = m_r a_i - F_i + m_r g (u_i . e_z)``, with F_i the
      prismatic joint's axial reaction on the rod (actuation included),
      ``a_i = l''_i - (l_i - s_r) |u'_i|^2`` the axial acceleration of the rod's
      barycenter and u_i the unit leg axis. At rest it is the reaction plus
      the rod's weight; in motion it carries the rod's inertia too.
    - Actuator force: ``-F_i`` (tension positive), what a sensor in the
      actuator would read.
    - Platform pose q = [x, y, z, alpha, beta, gamma] of P in B.

    With sampled plant output ports (the default), the reaction forces and
    accelerations belong to the step that produced the current state.

    .. pydrake_system::

        name: stewart_plant_readout
        input_ports:
        - plant_state
        - reaction_forces
        - generalized_acceleration
        output_ports:
        - limb_lengths
        - limb_forces
        - actuator_forces
        - platform_pose
    """

    def __init__(self, plant: MultibodyPlant, model: StewartModel):
        super().__init__()
        self.set_name("stewart_plant_readout")
        legs = model.geometry.legs
        self._m_rod = legs.rod_mass
        self._s_rod = legs.rod_barycenter_from_platform
        self._g = -float(plant.gravity_field().gravity_vector()[2])
        # Row i of R_BC_i: e_z^T R_BC_i, split by column for the vertical component of the leg axis.
        self._Rz0, self._Rz1, self._Rz2 = (model.R_BC[:, 2, k].copy() for k in range(3))
        nq = plant.num_positions()
        self._u0 = np.array([j.position_start() for j in model.universal_joints])
        self._l = np.array([j.position_start() for j in model.prismatic_joints])
        self._u0d = nq + np.array([j.velocity_start() for j in model.universal_joints])
        self._ld = nq + np.array([j.velocity_start() for j in model.prismatic_joints])
        self._ldd = np.array([j.velocity_start() for j in model.prismatic_joints])
        self._prismatic_index = [int(j.index()) for j in model.prismatic_joints]
        self._platform_q = model.platform.floating_positions_start()

        self._state_port = self.DeclareVectorInputPort("plant_state", nq + plant.num_velocities())
        self._reaction_port = self.DeclareAbstractInputPort(
            "reaction_forces", AbstractValue.Make([SpatialForce()] * plant.num_joints())
        )
        self._vdot_port = self.DeclareVectorInputPort("generalized_acceleration", plant.num_velocities())
        self._lengths_port = self.DeclareVectorOutputPort("limb_lengths", 6, self._CalcLengths)
        self._forces_port = self.DeclareVectorOutputPort("limb_forces", 6, self._CalcForces)
        self._actuator_port = self.DeclareVectorOutputPort("actuator_forces", 6, self._CalcActuatorForces)
        self._pose_port = self.DeclareVectorOutputPort("platform_pose", 6, self._CalcPose)

    def _axial_reactions(self, context) -> np.ndarray:
        reactions = self._reaction_port.Eval(context)
        return np.array([reactions[j].translational()[2] for j in self._prismatic_index])

    def _CalcLengths(self, context, output: BasicVector):
        output.SetFromVector(self._state_port.Eval(context)[self._l])

    def _CalcForces(self, context, output: BasicVector):
        x = self._state_port.Eval(context)
        t0, t1 = x[self._u0], x[self._u0 + 1]
        t0d, t1d = x[self._u0d], x[self._u0d + 1]
        l = x[self._l]
        ldd = self._vdot_port.Eval(context)[self._ldd]
        # Leg axis in the universal joint's parent frame [s1, -s0 c1, c0 c1], then its vertical component in B.
        c1 = np.cos(t1)
        u_z = self._Rz0 * np.sin(t1) - self._Rz1 * np.sin(t0) * c1 + self._Rz2 * np.cos(t0) * c1
        axial_acc = ldd - (l - self._s_rod) * ((t0d * c1) ** 2 + t1d**2)
        f = self._m_rod * (axial_acc + self._g * u_z) - self._axial_reactions(context)
        output.SetFromVector(f)

    def _CalcActuatorForces(self, context, output: BasicVector):
        output.SetFromVector(-self._axial_reactions(context))

    def _CalcPose(self, context, output: BasicVector):
        x = self._state_port.Eval(context)
        k = self._platform_q
        w, a, b, c = x[k : k + 4] / np.linalg.norm(x[k : k + 4])
        R = np.array(
            [
                [1 - 2 * (b * b + c * c), 2 * (a * b - c * w), 2 * (a * c + b * w)],
                [2 * (a * b + c * w), 1 - 2 * (a * a + c * c), 2 * (b * c - a * w)],
                [2 * (a * c - b * w), 2 * (b * c + a * w), 1 - 2 * (a * a + b * b)],
            ]
        )
        output.SetFromVector(pose_from_rotation(R, x[k + 4 : k + 7]))
