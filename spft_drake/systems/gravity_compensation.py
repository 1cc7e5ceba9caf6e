"""Gravity compensation as a LeafSystem: raw wrench + pose -> external wrench (eq. 13).

``F_ext = G f - w [S_G; C x S_G]`` with the model (w, C) of
``spft_drake.core.gravity.GravityModel`` held in the Context, so one diagram
can run with any calibration and a calibration run can replace it while the
simulation (or the machine) runs.
"""

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from spft_drake.core.gravity import GravityModel, load_calibration, weight_wrench

#: Layout of the ``gravity_model`` output (and of the state): [w (N), C_x, C_y, C_z (m, in P)].
GRAVITY_MODEL_SIZE = 4
#: Layout of the ``gravity_model_update`` input: [valid, w, C_x, C_y, C_z]; latched when valid >= 0.5.
GRAVITY_MODEL_UPDATE_VALID = 0
GRAVITY_MODEL_UPDATE_SIZE = 5


def gravity_model_to_vector(model: GravityModel) -> np.ndarray:
    """[w, C_x, C_y, C_z], the layout of the ``gravity_model`` port."""
    return np.concatenate([[model.weight], model.barycenter])


def gravity_model_update_vector(model: GravityModel | None) -> np.ndarray:
    """[valid, w, C_x, C_y, C_z] for the ``gravity_model_update`` port; None gives valid = 0."""
    if model is None:
        return np.zeros(GRAVITY_MODEL_UPDATE_SIZE)
    return np.concatenate([[1.0], gravity_model_to_vector(model)])


def _check_model(model: GravityModel) -> None:
    if model.model != "paper":
        raise ValueError(f"GravityCompensationSystem implements the 'paper' model only, got {model.model!r}")
    w, C = model.weight, np.asarray(model.barycenter, dtype=float)
    if not (math.isfinite(w) and w > 0) or C.shape != (3,) or not np.all(np.isfinite(C)):
        raise ValueError(f"gravity model needs a positive weight and a finite barycenter (3,), got {model!r}")


@dataclass
class GravityCompensationConfig:
    """Numbers of the gravity compensation system.

    Attributes:
        model_update_period: How often a valid ``gravity_model_update`` input
            is copied into the model in force, s (a calibration result need
            not take effect within one sample).
    """

    model_update_period: float = 0.1


class GravityCompensationSystem(LeafSystem):
    """External wrench on the platform: the raw ``G f`` less the moving system's weight.

    .. pydrake_system::

        name: GravityCompensationSystem
        input_ports:
        - raw_wrench
        - X_BP
        - gravity_model_update (optional)
        output_ports:
        - external_wrench
        - gravity_model

    ``raw_wrench`` (6) is ``G f`` [F; M] (N, N·m) at o1 in P; ``X_BP`` (6)
    the pose [x, y, z, alpha, beta, gamma]. ``external_wrench`` (6) is
    ``raw_wrench - w [S_G; C x S_G]``, ``S_G = R^T [0, 0, -1]``; it is
    computed from the inputs and the model, once per new input sample.

    The model in force, [w, C_x, C_y, C_z], is a discrete state group (output
    as ``gravity_model``). Its default comes from the constructor; a Context
    may hold another one (``set_gravity_model``), and a calibration run
    replaces it at run time through ``gravity_model_update``
    ([valid, w, C_x, C_y, C_z]): every ``config.model_update_period`` a
    periodic update copies that input into the state when it is connected,
    valid >= 0.5, w > 0 and everything finite; otherwise the model is kept.
    """

    def __init__(self, gravity: GravityModel | str | Path, config: GravityCompensationConfig | None = None):
        """Builds the system.

        Args:
            gravity: The default model, or a calibration file to read it from
                (``spft_drake.core.gravity.load_calibration``).
            config: Model update period; defaults if None.

        Raises:
            SpftInputError: the calibration file does not parse or is out of range.
            ValueError: the model is not a 'paper' model with w > 0 and a finite C.
        """
        super().__init__()
        config = GravityCompensationConfig() if config is None else config
        if not (math.isfinite(config.model_update_period) and config.model_update_period > 0):
            raise ValueError(f"model_update_period must be positive and finite, got {config.model_update_period!r}")
        model = gravity if isinstance(gravity, GravityModel) else load_calibration(Path(gravity))
        _check_model(model)
        self._config = config

        self._raw_port = self.DeclareVectorInputPort("raw_wrench", 6)
        self._pose_port = self.DeclareVectorInputPort("X_BP", 6)
        self._update_port = self.DeclareVectorInputPort("gravity_model_update", GRAVITY_MODEL_UPDATE_SIZE)
        self._model_index = self.DeclareDiscreteState(BasicVector(gravity_model_to_vector(model)))
        self._external_port = self.DeclareVectorOutputPort(
            "external_wrench",
            6,
            self._CalcExternalWrench,
            prerequisites_of_calc={
                self._raw_port.ticket(),
                self._pose_port.ticket(),
                self.discrete_state_ticket(self._model_index),
            },
        )
        self._model_port = self.DeclareStateOutputPort("gravity_model", self._model_index)
        self.DeclarePeriodicDiscreteUpdateEvent(config.model_update_period, 0.0, self._LatchModelUpdate)
        self.set_name("gravity_compensation")

    @property
    def config(self) -> GravityCompensationConfig:
        return self._config

    def get_gravity_model(self, context) -> GravityModel:
        """The model in force in this system's ``context``."""
        x = context.get_discrete_state(self._model_index).get_value()
        return GravityModel(weight=float(x[0]), barycenter=np.array(x[1:]))

    def set_gravity_model(self, context, model: GravityModel) -> None:
        """Put ``model`` in force in this system's ``context`` (e.g. between AdvanceTo calls)."""
        _check_model(model)
        context.SetDiscreteState(int(self._model_index), gravity_model_to_vector(model))

    def _CalcExternalWrench(self, context, output):
        w, cx, cy, cz = context.get_discrete_state(self._model_index).get_value().tolist()
        output.set_value(self._raw_port.Eval(context) - weight_wrench(w, (cx, cy, cz), self._pose_port.Eval(context)))

    def _LatchModelUpdate(self, context, discrete_state):
        if not self._update_port.HasValue(context):
            return
        u = self._update_port.Eval(context)
        if u[GRAVITY_MODEL_UPDATE_VALID] >= 0.5 and np.all(np.isfinite(u)) and u[1] > 0:
            discrete_state.set_value(self._model_index, u[1:])
