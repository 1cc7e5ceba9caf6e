"""Limb encoders and load cells: sampled, quantised, noisy, with offset and gain error."""

import dataclasses
import threading
from collections.abc import Callable

import numpy as np
from pydrake.systems.framework import LeafSystem

from spft_drake.schema import integer, number, vector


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

    sample_rate: float = number(1000.0, gt=0.0, le=1e5, unit="Hz")
    encoder_resolution: float = number(5.0e-5, ge=0.0, le=1e-2, unit="m")
    encoder_noise_std: float = number(0.0, ge=0.0, le=1e-2, unit="m")
    load_cell_noise_std: float = number(0.0, ge=0.0, le=1e4, unit="N")
    load_cell_common_noise_std: float = number(0.0, ge=0.0, le=1e4, unit="N")
    load_cell_offset: list[float] = vector([0.0] * 6, length=6, ge=-1e5, le=1e5, unit="N")
    load_cell_gain_error: list[float] = vector([0.0] * 6, length=6, gt=-1.0, le=1.0)
    seed: int = integer(0, ge=0, le=2**32 - 1)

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


#: Standard normals each sample draws: six encoders, six load cells, one common-mode.
DRAWS_PER_SAMPLE = 13


class SampleNoise:
    """The noise of sample k, a pure function of (config, k).

    Sample k gets standard normals ``13 k .. 13 k + 12`` of the stream of a
    PCG64 generator seeded with ``config.seed``: n_0..5 for the encoders,
    n_6..11 for the load cells, n_12 common to all cells. ``row(k)`` returns
    them already in the sensor model's terms:

    - ``encoder[i] = sigma_e n_i``, added to the length before quantisation;
    - ``load_cell[i] = sigma n_(6+i)`` and ``common = sigma_c n_12``, added
      (with the offset, in ``measure_forces``' order) to ``(1 + gain_i) f_i``.

    Rows are drawn a block at a time and memoised (a few blocks at most,
    redrawn on demand from the block's stored generator state), so a sample
    costs an array lookup instead of a generator reload. The memo caches a pure
    function: which Contexts asked before cannot change a row.
    """

    BLOCK = 1024
    KEEP = 4

    def __init__(self, config: LimbSensorConfig):
        self._encoder_std = config.encoder_noise_std
        self._load_cell_std = config.load_cell_noise_std
        self._common_std = config.load_cell_common_noise_std
        self._bitgen = np.random.PCG64(config.seed)
        self._gen = np.random.Generator(self._bitgen)
        self._starts = [self._bitgen.state]  # generator state at the start of block b
        self._blocks: dict[int, np.ndarray] = {}
        self._lock = threading.Lock()

    def row(self, k: int) -> tuple[list[float], list[float], float]:
        """(encoder, load_cell, common) noise of sample k."""
        block, i = self.row_in_block(k)
        row = block[i].tolist()
        return row[0:6], row[6:12], row[12]

    def row_in_block(self, k: int) -> tuple[np.ndarray, int]:
        """(its block, i): sample k's noise is ``block[i]``, [encoder (6), load_cell (6), common], as ``row(k)``."""
        b, i = divmod(k, self.BLOCK)
        block = self._blocks.get(b)
        if block is None:
            block = self._make(b)
        return block, i

    def block_lookup(self) -> tuple[dict, Callable[[int], np.ndarray]]:
        """(memo, make): block b (rows ``b BLOCK ..``, read-only) is ``memo.get(b)``, or ``make(b)`` when that is
        None; ``row_in_block`` without its call, for the compiled 1 kHz sample."""
        return self._blocks, self._make

    def _make(self, b: int) -> np.ndarray:
        with self._lock:
            while len(self._starts) <= b:  # walk the stream up to block b (once)
                self._draw(len(self._starts) - 1)
            block = self._draw(b)
            if len(self._blocks) >= self.KEEP:
                del self._blocks[next(iter(self._blocks))]
            self._blocks[b] = block
            return block

    def _draw(self, b: int) -> np.ndarray:
        self._bitgen.state = self._starts[b]
        n = self._gen.standard_normal((self.BLOCK, DRAWS_PER_SAMPLE))
        if len(self._starts) == b + 1:
            self._starts.append(self._bitgen.state)
        block = np.empty_like(n)
        block[:, 0:6] = self._encoder_std * n[:, 0:6]
        block[:, 6:12] = self._load_cell_std * n[:, 6:12]
        block[:, 12] = self._common_std * n[:, 12]
        block.flags.writeable = False
        return block


class LimbSensorModel:
    """``measure_lengths`` and ``measure_forces`` for one sample, on plain floats.

    ``measure(k, lengths, forces)`` applies sample k's noise
    (``SampleNoise.row(k)``): the same readings as the numpy functions, in
    a few microseconds (six floats per sensor kind: plain Python beats numpy
    here). Shared by ``LimbSensors`` and the station's
    ``readout.StewartPlantIO``.
    """

    def __init__(self, config: LimbSensorConfig, encoder_offset=None):
        """Args: config: the sensor figures; encoder_offset: each encoder's zero offset, m (None: zero),
        added to the length with the encoder's noise, before quantisation."""
        self._config = config
        self._noise = SampleNoise(config)
        offset = np.zeros(6) if encoder_offset is None else np.asarray(encoder_offset, dtype=float)
        self._encoder_offset = offset.tolist() if np.any(offset != 0.0) else None
        #: ``noise(k)``: sample k's (encoder, load_cell, common) noise (``SampleNoise.row``), the encoder
        #: offsets added to the encoder part; bound once, so the 1 kHz sample pays no extra call without them.
        self.noise = self._noise.row if self._encoder_offset is None else self._offset_noise
        #: The noise (``SampleNoise``), the encoder offsets not added (the compiled sample adds them).
        self.sample_noise = self._noise
        self._resolution = config.encoder_resolution
        self._gain = (1.0 + np.asarray(config.load_cell_gain_error, dtype=float)).tolist()
        self._offset = np.asarray(config.load_cell_offset, dtype=float).tolist()

    @property
    def config(self) -> LimbSensorConfig:
        return self._config

    @property
    def encoder_offsets(self) -> list[float]:
        """Each encoder's zero offset, m (zeros without offsets)."""
        return [0.0] * 6 if self._encoder_offset is None else list(self._encoder_offset)

    @property
    def resolution(self) -> float:
        return self._resolution

    @property
    def gain(self) -> list[float]:
        """1 + gain error, per cell."""
        return self._gain

    @property
    def offset(self) -> list[float]:
        return self._offset

    def _offset_noise(self, k: int) -> tuple[list[float], list[float], float]:
        encoder, load_cell, common = self._noise.row(k)
        return [e + o for e, o in zip(encoder, self._encoder_offset, strict=True)], load_cell, common

    def measure(self, k: int, lengths, forces) -> list[float]:
        """Sample k's readings: six encoder lengths (m) then six load-cell forces (N)."""
        encoder, load_cell, common = self.noise(k)
        res = self._resolution
        try:
            if res > 0:
                readings = [res * round((l + e) / res) for l, e in zip(lengths, encoder, strict=True)]
            else:
                readings = [l + e for l, e in zip(lengths, encoder, strict=True)]
        except (ValueError, OverflowError):  # a non-finite length: let numpy carry the nan / inf through
            readings = measure_lengths(self._config, np.add(lengths, encoder), np.zeros(6)).tolist()
        readings += [
            g * f + o + e + common for g, f, o, e in zip(self._gain, forces, self._offset, load_cell, strict=True)
        ]
        return readings


class LimbSensors(LeafSystem):
    """Six limb-length encoders and six axial load cells, sampled and held.

    Every 1/sample_rate seconds (and once at initialisation) the system reads
    the true limb lengths and limb forces, applies ``measure_lengths`` and
    ``measure_forces`` with that sample's standard-normal draws
    (``LimbSensorModel``), and holds the result in discrete state; the
    measured outputs are those state groups (reading them runs no Python).
    The noise of sample k is ``SampleNoise.row(k)`` and the sample count k
    lives in the Context: readings are a function of the seed and the inputs
    only, and a cloned Context carries its own place in the stream.

    .. pydrake_system::

        name: limb_sensors
        input_ports:
        - limb_lengths_true
        - limb_forces_true
        output_ports:
        - limb_lengths_measured
        - limb_forces_measured

    Units: m for lengths, N (tension positive) for forces. The simulated
    station does not use this system: its ``readout.StewartPlantIO`` applies
    the same ``LimbSensorModel`` to the plant directly.
    """

    def __init__(self, config: LimbSensorConfig):
        super().__init__()
        self.set_name("limb_sensors")
        self._model = LimbSensorModel(config)
        self._lengths_in = self.DeclareVectorInputPort("limb_lengths_true", 6)
        self._forces_in = self.DeclareVectorInputPort("limb_forces_true", 6)
        self._lengths_state = self.DeclareDiscreteState(6)
        self._forces_state = self.DeclareDiscreteState(6)
        self._count_state = self.DeclareDiscreteState(1)  # samples taken so far
        self.DeclarePeriodicDiscreteUpdateEvent(1.0 / config.sample_rate, 0.0, self._Sample)
        self.DeclareInitializationDiscreteUpdateEvent(self._Sample)
        self._lengths_out = self.DeclareStateOutputPort("limb_lengths_measured", self._lengths_state)
        self._forces_out = self.DeclareStateOutputPort("limb_forces_measured", self._forces_state)

    @property
    def config(self) -> LimbSensorConfig:
        return self._model.config

    def _Sample(self, context, discrete_state):
        # discrete_state arrives holding the current values (Drake's contract for update handlers).
        count = discrete_state.get_mutable_value(self._count_state)
        k = int(count[0])
        count[0] = k + 1.0
        readings = self._model.measure(
            k, self._lengths_in.Eval(context).tolist(), self._forces_in.Eval(context).tolist()
        )
        discrete_state.get_mutable_value(self._lengths_state)[:] = readings[0:6]
        discrete_state.get_mutable_value(self._forces_state)[:] = readings[6:12]
