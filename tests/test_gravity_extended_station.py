"""The extended gravity model on Drake's multibody station: it recovers what the plant was built with.

The station's legs are Drake bodies (10 kg cylinders, 4 kg rods) and its load
cells carry seeded as-built offsets; the estimator is told neither. A
calibration run through the station's ports, identifying the extended model,
must find the legs' two parameters (from the plant's leg masses), the six
offsets (from the as-built draw) and the rigid system's w and C (from the
data files), and leave a static residual near zero where the paper's model
leaves tens of newtons.
"""

import numpy as np
import pytest

from spft_drake.core.calibration_poses import calibration_poses
from spft_drake.core.gravity import identify_gravity
from spft_drake.core.gravity_extended import true_leg_parameters
from spft_drake.stations import load_scenario
from spft_drake.stations.stewart_station import (
    as_built_sensor_config,
    nominal_geometry,
    rigid_system_mass,
)
from spft_drake.systems.calibration_run import CalibrationRunConfig

pytestmark = pytest.mark.sim


def test_extended_identification_on_the_station_recovers_legs_offsets_weight_and_barycenter(calibrate_on_station):
    scenario = load_scenario(
        overrides=(
            "sensors: {load_cell_noise_std: 0.0, load_cell_common_noise_std: 0.0, encoder_resolution: 0.0}\n"
            "as_built: {load_cell_offset_std: 4.0, seed: 7}\n"
        )
    )
    geometry = nominal_geometry(scenario)
    config = CalibrationRunConfig(settle_time=0.2, average_time=0.05, max_speed=0.1, max_angular_speed=0.3)
    ident, data = calibrate_on_station(scenario, config, calibration_poses(geometry, 12))
    model = ident.model
    assert model.model == "extended"

    # What the plant was built with.
    mass, C = rigid_system_mass(scenario)
    offsets = np.asarray(as_built_sensor_config(scenario).load_cell_offset)
    assert np.abs(offsets).max() > 2.0  # the draw is not trivially small
    legs = true_leg_parameters(geometry)
    # Noiseless sensors: what is left is how far the platform has settled and
    # the statics of the legs (measured: w 3e-4 N, C 2e-8 m, offsets 5e-5 N,
    # legs 6e-5, residual 3e-7 N); tolerances about 100x that.
    assert abs(model.weight - mass * geometry.gravity) < 0.05, (model.weight, mass * geometry.gravity)
    np.testing.assert_allclose(model.barycenter, C, atol=2e-6)
    np.testing.assert_allclose(model.load_cell_offsets, offsets, atol=5e-3)
    np.testing.assert_allclose(model.leg_parameters, legs, atol=5e-3)
    assert ident.residual_rms_force < 1e-4 and ident.residual_rms_torque < 1e-4

    # The paper's model on the same data cannot: tens of newtons of misfit.
    paper = identify_gravity(data.poses, data.wrenches)
    assert paper.residual_rms_force > 100 * ident.residual_rms_force
    assert paper.residual_rms_force > 2.0
