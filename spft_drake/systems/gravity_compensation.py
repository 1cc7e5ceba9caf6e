"""Gravity compensation as a LeafSystem: raw wrench + pose -> external wrench (eq. 13).

``F_ext = G f - (the unloaded G f the model predicts)`` with the parameters
of ``spft_drake.core.gravity.GravityModel`` held in the Context, so one
diagram can run with any calibration and a calibration run can replace it
while the simulation (or the machine) runs. The paper's model is
``w [S_G; C x S_G]``; the extended one adds the legs' weight and the
load-cell offsets (``spft_drake.core.gravity_extended``).
"""

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.gravity import GravityModel, load_calibration, model_wrench
from spft_drake.schema import number

#: Layout of the ``gravity_model`` output (and of the state): [w (N), C_x, C_y, C_z (m, in P),
#: p_c (N·m), p_r (N), o_1..o_6 (N)]; the last eight are zero for the paper's model.
GRAVITY_MODEL_SIZE = 12
#: Layout of the ``gravity_model_update`` input: [valid, the 12 above]; latched when valid >= 0.5.
GRAVITY_MODEL_UPDATE_VALID = 0
GRAVITY_MODEL_UPDATE_SIZE = 1 + GRAVITY_MODEL_SIZE


def gravity_model_to_vector(model: GravityModel) -> np.ndarray:
    """[w, C_x, C_y, C_z, p_c, p_r, o_1..o_6], the layout of the ``gravity_model`` port."""
    vector = np.zeros(GRAVITY_MODEL_SIZE)
    vector[0], vector[1:4] = model.weight, model.barycenter
    if model.model == "extended":
        vector[4:6], vector[6:] = model.leg_parameters, model.load_cell_offsets
    return vector


def gravity_model_from_vector(vector, geometry: PlatformGeometry | None) -> GravityModel:
    """The inverse of ``gravity_model_to_vector``: "paper" when the last eight are zero."""
    x = np.asarray(vector, dtype=float)
    if not np.any(x[4:]):
        return GravityModel(weight=float(x[0]), barycenter=x[1:4].copy())
    return GravityModel(
        weight=float(x[0]),
        barycenter=x[1:4].copy(),
        model="extended",
        leg_parameters=x[4:6].copy(),
        load_cell_offsets=x[6:].copy(),
        geometry=geometry,
    )


def gravity_model_update_vector(model: GravityModel | None) -> np.ndarray:
    """[valid, the model's 12 numbers] for the ``gravity_model_update`` port; None gives valid = 0."""
    if model is None:
        return np.zeros(GRAVITY_MODEL_UPDATE_SIZE)
    return np.concatenate([[1.0], gravity_model_to_vector(model)])


def _check_model(model: GravityModel, geometry: PlatformGeometry | None) -> None:
    w, C = model.weight, np.asarray(model.barycenter, dtype=float)
    if not (math.isfinite(w) and w > 0) or C.shape != (3,) or not np.all(np.isfinite(C)):
        raise ValueError(f"gravity model needs a positive weight and a finite barycenter (3,), got {model!r}")
    if model.model == "extended":
        if geometry is None:
            raise ValueError("an extended gravity model needs the system to be built with the platform geometry")
        if not np.all(np.isfinite(gravity_model_to_vector(model))):
            raise ValueError(f"gravity model parameters must be finite, got {model!r}")


@dataclass
class GravityCompensationConfig:
    """Numbers of the gravity compensation system.

    Attributes:
        model_update_period: How often a valid ``gravity_model_update`` input
            is copied into the model in force, s (a calibration result need
            not take effect within one sample).
    """

    model_update_period: float = number(0.1, gt=0.0, le=60.0, unit="s")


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
    ``raw_wrench - w [S_G; C x S_G]``, ``S_G = R^T [0, 0, -1]``, less the
    legs' and offsets' terms when the model has them; it is computed from
    the inputs and the model, once per new input sample.

    The model in force (``GRAVITY_MODEL_SIZE`` numbers, see
    ``gravity_model_to_vector``) is a discrete state group (output as
    ``gravity_model``). Its default comes from the constructor; a Context
    may hold another one (``set_gravity_model``), and a calibration run
    replaces it at run time through ``gravity_model_update`` ([valid, the
    model]): every ``config.model_update_period`` a periodic update copies
    that input into the state when it is connected, valid >= 0.5, w > 0,
    everything finite, and (for an extended model) the system has a
    geometry; otherwise the model is kept.
    """

    def __init__(
        self,
        gravity: GravityModel | str | Path,
        config: GravityCompensationConfig | None = None,
        geometry: PlatformGeometry | None = None,
    ):
        """Builds the system.

        Args:
            gravity: The default model, or a calibration file to read it from
                (``spft_drake.core.gravity.load_calibration``).
            config: Model update period; defaults if None.
            geometry: The platform model, for extended models (the default
                model's own geometry if None and it has one). Without one the
                system runs the paper's model only.

        Raises:
            SpftInputError: the calibration file does not parse or is out of range.
            ValueError: the model has w <= 0, a non-finite parameter, or is
                extended with no geometry.
        """
        super().__init__()
        config = GravityCompensationConfig() if config is None else config
        if not (math.isfinite(config.model_update_period) and config.model_update_period > 0):
            raise ValueError(f"model_update_period must be positive and finite, got {config.model_update_period!r}")
        model = gravity if isinstance(gravity, GravityModel) else load_calibration(Path(gravity), geometry)
        self._geometry = geometry if geometry is not None else model.geometry
        _check_model(model, self._geometry)
        self._config = config
        # (model and pose bytes, model_wrench there) of the last external wrench computed.
        self._last_prediction = (None, None)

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
        return gravity_model_from_vector(context.get_discrete_state(self._model_index).get_value(), self._geometry)

    def set_gravity_model(self, context, model: GravityModel) -> None:
        """Put ``model`` in force in this system's ``context`` (e.g. between AdvanceTo calls)."""
        _check_model(model, self._geometry)
        context.SetDiscreteState(int(self._model_index), gravity_model_to_vector(model))

    def _CalcExternalWrench(self, context, output):
        x = context.get_discrete_state(self._model_index).get_value()
        q = self._pose_port.Eval(context)
        # The prediction depends on the model and the pose only, which stay put while the platform
        # rests (the raw wrench changes every sample): the last one is kept, keyed by their bytes.
        key = x.tobytes() + q.tobytes()
        last_key, predicted = self._last_prediction  # one read: replaced whole, never changed in place
        if key != last_key:
            x = x.tolist()
            # The same function the offline chain subtracts (spft estimate reproduces this output).
            predicted = model_wrench(x[0], x[1:4], q, geometry=self._geometry, leg_parameters=x[4:6], offsets=x[6:])
            self._last_prediction = (key, predicted)
        output.set_value(self._raw_port.Eval(context) - predicted)

    def _LatchModelUpdate(self, context, discrete_state):
        if not self._update_port.HasValue(context):
            return
        u = self._update_port.Eval(context)
        usable = u[GRAVITY_MODEL_UPDATE_VALID] >= 0.5 and np.all(np.isfinite(u)) and u[1] > 0
        if usable and (self._geometry is not None or not np.any(u[5:])):
            discrete_state.set_value(self._model_index, u[1:])
