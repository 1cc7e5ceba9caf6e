"""Limb encoders and load cells: sampled, quantised, noisy, with offset and gain error."""

import dataclasses

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem


@dataclasses.dataclass
class LimbSensorConfig:
    """Figures of the six encoders and six load cells (SI units).

    Attributes:
        sample_rate: Samples per second of both sensor kinds (Hz).
        encoder_resolution: Encoder quantum (m); 0 turns quantisation off.
        encoder_noise_std: Gaussian noise added before quantisation (m).
        load_cell_noise_std: Independent Gaussian noise of each load cell (N).
        load_cell_common_noise_std: Common-mode Gaussian noise, the same draw
            on all six cells (shared excitation / ADC reference), N.
        load_cell_offset: Offset of each cell (N).
        load_cell_gain_error: Relative gain error of each cell (0.01 = +1 %).
        seed: Seed of the noise; the same seed gives the same readings.
    """

    sample_rate: float = 1000.0
    encoder_resolution: float = 5.0e-5
    encoder_noise_std: float = 0.0
    load_cell_noise_std: float = 0.0
    load_cell_common_noise_std: float = 0.0
    load_cell_offset: list[float] = dataclasses.field(default_factory=lambda: [0.0] * 6)
    load_cell_gain_error: list[float] = dataclasses.field(default_factory=lambda: [0.0] * 6)
    seed: int = 0

    def __post_init__(self):
        if not self.sample_rate > 0:
            raise ValueError(f"sample_rate must be positive, got {self.sample_rate!r}")
        for name in ("encoder_resolution", "encoder_noise_std", "load_cell_noise_std", "load_cell_common_noise_std"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} must be non-negative, got {getattr(self, name)!r}")
        for name in ("load_cell_offset", "load_cell_gain_error"):
            if len(getattr(self, name)) != 6:
                raise ValueError(f"{name} needs six values, got {getattr(self, name)!r}")


def measure_lengths(config: LimbSensorConfig, lengths, noise) -> np.ndarray:
    """Encoder model: ``res * round((l + sigma_e n) / res)`` for standard normal n."""
    value = np.asarray(lengths, dtype=float) + config.encoder_noise_std * np.asarray(noise)
    res = config.encoder_resolution
    return res * np.round(value / res) if res > 0 else value


def measure_forces(config: LimbSensorConfig, forces, noise, common_noise: float) -> np.ndarray:
    """Load-cell model: ``(1 + gain_i) f_i + offset_i + sigma n_i + sigma_c n_c``."""
    gain = 1.0 + np.asarray(config.load_cell_gain_error)
    return (
        gain * np.asarray(forces, dtype=float)
        + np.asarray(config.load_cell_offset)
        + config.load_cell_noise_std * np.asarray(noise)
        + config.load_cell_common_noise_std * common_noise
    )


def _pack128(x: int) -> np.ndarray:
    """A 128-bit integer as four 32-bit words, each exact in a double."""
    return np.array([(x >> (32 * k)) & 0xFFFFFFFF for k in range(4)], dtype=float)


def _unpack128(words) -> int:
    return sum(int(w) << (32 * k) for k, w in enumerate(words))


class LimbSensors(LeafSystem):
    """Six limb-length encoders and six axial load cells, sampled and held.

    Every 1/sample_rate seconds (and once at initialisation) the system reads
    the true limb lengths and limb forces, applies ``measure_lengths`` and
    ``measure_forces`` with fresh standard-normal draws, and holds the result.
    Noise comes from a PCG64 generator whose 128-bit state lives in the
    Context (a discrete state group of four exact 32-bit words, advanced by
    each sample): readings are a function of the seed and the inputs only,
    and a cloned Context carries its own generator.

    .. pydrake_system::

        name: limb_sensors
        input_ports:
        - limb_lengths_true
        - limb_forces_true
        output_ports:
        - limb_lengths_measured
        - limb_forces_measured

    Units: m for lengths, N (tension positive) for forces.
    """

    def __init__(self, config: LimbSensorConfig):
        super().__init__()
        self.set_name("limb_sensors")
        self._config = config
        self._lengths_in = self.DeclareVectorInputPort("limb_lengths_true", 6)
        self._forces_in = self.DeclareVectorInputPort("limb_forces_true", 6)
        self._readings = self.DeclareDiscreteState(12)
        # The PCG64 generator's 128-bit state, as four exact 32-bit words (its
        # increment depends on the seed only and never changes).
        seeded = np.random.PCG64(config.seed).state
        self._inc = seeded["state"]["inc"]
        self._rng_state = self.DeclareDiscreteState(_pack128(seeded["state"]["state"]))
        # Scratch generator: reloaded from the Context at every sample, so it holds no state of its own.
        self._bitgen = np.random.PCG64()
        self._gen = np.random.Generator(self._bitgen)
        period = 1.0 / config.sample_rate
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._Sample)
        self.DeclareInitializationDiscreteUpdateEvent(self._Sample)
        self._lengths_out = self.DeclareVectorOutputPort(
            "limb_lengths_measured",
            6,
            self._CalcLengths,
            prerequisites_of_calc={self.discrete_state_ticket(self._readings)},
        )
        self._forces_out = self.DeclareVectorOutputPort(
            "limb_forces_measured",
            6,
            self._CalcForces,
            prerequisites_of_calc={self.discrete_state_ticket(self._readings)},
        )

    @property
    def config(self) -> LimbSensorConfig:
        return self._config

    def _Sample(self, context, discrete_state):
        rng = context.get_discrete_state(self._rng_state).value()
        self._bitgen.state = {
            "bit_generator": "PCG64",
            "state": {"state": _unpack128(rng), "inc": self._inc},
            "has_uint32": 0,
            "uinteger": 0,
        }
        noise = self._gen.standard_normal(13)
        lengths = measure_lengths(self._config, self._lengths_in.Eval(context), noise[0:6])
        forces = measure_forces(self._config, self._forces_in.Eval(context), noise[6:12], noise[12])
        discrete_state.get_mutable_vector(self._readings).SetFromVector(np.concatenate([lengths, forces]))
        discrete_state.get_mutable_vector(self._rng_state).SetFromVector(_pack128(self._bitgen.state["state"]["state"]))

    def _CalcLengths(self, context, output: BasicVector):
        output.SetFromVector(context.get_discrete_state(self._readings).value()[0:6])

    def _CalcForces(self, context, output: BasicVector):
        output.SetFromVector(context.get_discrete_state(self._readings).value()[6:12])
