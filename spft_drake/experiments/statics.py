"""What the legs' weight alone predicts for an experiment (closed-form statics, no simulation).

The paper's gravity model ``w [S_G; C x S_G]`` has no term for the legs: the
lateral force each leg's weight puts on the platform
(``multibody.leg_statics.leg_weight_wrench``) reaches ``G f`` but not the
model. On the nominal machine with noise-free sensors the raw reading at
rest is ``W_rigid(q) + W_load(q) + W_legs(q)``; fitting the model to the
unloaded calibration poses absorbs part of ``W_legs`` into ``w`` and ``C``
and leaves the rest as a pose-dependent error. This module computes that
error, so a report can say how much of a measured error the legs' weight
explains, independently of the simulation.
"""

import numpy as np

from spft_drake.core.gravity import GravityIdentification, identify_gravity, weight_wrench
from spft_drake.multibody.leg_statics import leg_weight_wrench
from spft_drake.stations.stewart_station import nominal_geometry, rigid_system_mass


def unloaded_reading(scenario, poses) -> np.ndarray:
    """Noise-free raw G f of the unloaded nominal machine at rest: rigid system plus legs, (n, 6)."""
    geometry = nominal_geometry(scenario)
    mass, barycenter = rigid_system_mass(scenario)
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    return weight_wrench(mass * geometry.gravity, barycenter, poses) + leg_weight_wrench(geometry, poses)


def leg_weight_fit(scenario, calibration_poses, *, model: str = "paper") -> GravityIdentification:
    """The gravity model a noise-free calibration on these poses would identify."""
    geometry = nominal_geometry(scenario)
    return identify_gravity(
        calibration_poses, unloaded_reading(scenario, calibration_poses), model=model, geometry=geometry
    )


def leg_weight_error(scenario, calibration_poses, poses, *, model: str = "paper") -> np.ndarray:
    """Compensated error the legs' weight leaves at ``poses`` after calibrating on ``calibration_poses``, (n, 6).

    A known load adds the same wrench to the reading and to the expected
    value, so this is also the error of a loaded measurement.
    """
    fit = leg_weight_fit(scenario, calibration_poses, model=model)
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    return fit.model.compensate(poses, unloaded_reading(scenario, poses))
