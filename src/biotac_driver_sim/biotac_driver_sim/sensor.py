"""The BioTac as a measuring device: resting levels, gains, noise, drift, filtering, ADC.

Everything here is a property of the sensor, never of the touched object: per-sensor
resting baselines and electrode gains (fixed for a physical hand, drawn from its seed),
white noise, slow drift, the 10-1040 Hz PAC band-pass and 12-bit quantisation. Keeping
this apart from the contact physics is what stops an object from being recognisable by a
level it alone carries.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Final

import numpy as np
from numpy.typing import NDArray
from scipy import signal
from tactile_common.layout import (
    ADC_MAX,
    ELECTRODES,
    N_COLUMNS,
    N_ELECTRODES,
    N_FINGERS,
    PAC,
    PAC_RATE_HZ,
    PDC,
    TAC,
    TDC,
)

from biotac_driver_sim.errors import SimulatorError

PAC_REST: Final[float] = 2048.0
PAC_BAND_HZ: Final[tuple[float, float]] = (10.0, 1040.0)

_NOISE_STD: Final[dict[str, float]] = {"tdc": 0.8, "tac": 1.5, "pdc": 1.5, "pac": 2.0, "ele": 3.0}
_DRIFT_OFFSET_STD: Final[dict[str, float]] = {
    "tdc": 20.0, "tac": 6.0, "pdc": 15.0, "pac": 2.0, "ele": 6.0, "ele_common": 12.0,
}
_DRIFT_SLOPE_STD: Final[dict[str, float]] = {"tdc": 4.0, "tac": 2.0, "pdc": 5.0, "ele": 4.0}


def unit_lowpass(white: NDArray[np.float64], bandwidth_hz: float,
                 rate_hz: float = PAC_RATE_HZ) -> NDArray[np.float64]:
    """White noise low-passed at ``bandwidth_hz`` (2nd-order), scaled to unit variance:
    the sensor-side fluctuations of the flat-slide protocol share one filter."""
    sos = signal.butter(2, bandwidth_hz, btype="lowpass", fs=rate_hz, output="sos")
    out: NDArray[np.float64] = signal.sosfilt(sos, white)
    # variance of filtered unit white noise ~ equivalent noise bandwidth / (fs / 2)
    out /= math.sqrt(1.11 * bandwidth_hz / (0.5 * rate_hz))
    return out


def _column_vector(values: dict[str, float]) -> NDArray[np.float64]:
    vec = np.zeros(N_COLUMNS)
    vec[TDC], vec[TAC], vec[PDC] = values["tdc"], values["tac"], values["pdc"]
    vec[PAC] = values.get("pac", 0.0)
    vec[ELECTRODES] = values["ele"]
    return vec


NOISE_STD: Final[NDArray[np.float64]] = _column_vector(_NOISE_STD)
"""White-noise standard deviation per column, in counts (noise_scale = 1)."""
_DRIFT_OFFSET_VEC: Final[NDArray[np.float64]] = _column_vector(_DRIFT_OFFSET_STD)
_DRIFT_SLOPE_VEC: Final[NDArray[np.float64]] = _column_vector(_DRIFT_SLOPE_STD)
# Built once: the stream draws a drift innovation every 10 ms tick.



@dataclass(frozen=True)
class HandSensors:
    """The five physical BioTacs of one hand: what differs from sensor to sensor.

    ``resting`` (5, 44) are the readings at rest without drift; ``electrode_gain``
    (5, 19) scales each electrode's contact response; ``slip_resonance_hz`` (5,) is the
    skin/fluid resonance that rings after a slip.
    """

    resting: NDArray[np.float64]
    electrode_gain: NDArray[np.float64]
    slip_resonance_hz: NDArray[np.float64]

    @classmethod
    def from_seed(cls, seed: int) -> HandSensors:
        """The hand with this seed (cached: the same seed is always the same hand)."""
        return _hand_from_seed(seed)


@lru_cache(maxsize=16)
def _hand_from_seed(seed: int) -> HandSensors:
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0xB107AC]))
    resting = np.empty((N_FINGERS, N_COLUMNS))
    resting[:, TDC] = rng.normal(2300.0, 150.0, N_FINGERS)
    resting[:, TAC] = rng.normal(2050.0, 40.0, N_FINGERS)
    resting[:, PDC] = rng.normal(2500.0, 120.0, N_FINGERS)
    resting[:, PAC] = rng.normal(PAC_REST, 15.0, (N_FINGERS, 1))
    resting[:, ELECTRODES] = rng.uniform(2000.0, 3300.0, (N_FINGERS, N_ELECTRODES))
    hand = HandSensors(
        resting=resting,
        electrode_gain=rng.uniform(0.8, 1.2, (N_FINGERS, N_ELECTRODES)),
        slip_resonance_hz=rng.uniform(220.0, 300.0, N_FINGERS),
    )
    for array in (hand.resting, hand.electrode_gain, hand.slip_resonance_hz):
        array.setflags(write=False)
    return hand


@dataclass(frozen=True)
class Drift:
    """Slow sensor drift over one window: an offset at its start and a linear change.

    Both are (5, 44) counts; the PAC columns share one value per finger.
    """

    offset: NDArray[np.float64]
    change: NDArray[np.float64]

    @classmethod
    def draw(cls, rng: np.random.Generator, scale: float) -> Drift:
        """Per-trial drift: temperature, fluid volume and electronics wander between trials."""
        offset = rng.normal(0.0, 1.0, (N_FINGERS, N_COLUMNS)) * _DRIFT_OFFSET_VEC
        offset[:, PAC] = offset[:, PAC.start : PAC.start + 1]
        offset[:, ELECTRODES] += rng.normal(0.0, _DRIFT_OFFSET_STD["ele_common"], (N_FINGERS, 1))
        change = rng.normal(0.0, 1.0, (N_FINGERS, N_COLUMNS)) * _DRIFT_SLOPE_VEC
        return cls(offset=offset * scale, change=change * scale)

    def frames(self, n_frames: int) -> NDArray[np.float64]:
        """The drift as (n_frames, 5, 44) offsets, ramping linearly across the window."""
        ramp = np.linspace(0.0, 1.0, n_frames)[:, None, None]
        out: NDArray[np.float64] = self.offset[None] + ramp * self.change[None]
        return out


DRIFT_TIME_CONSTANT_S: Final[float] = 120.0


class DriftProcess:
    """Continuous drift of a running hand: a mean-reverting random walk per channel.

    Its stationary spread equals the per-trial drift of :class:`Drift`, so streamed and
    directly generated trials drift alike. ``shift`` carries a trial's drift change over.
    """

    def __init__(self, rng: np.random.Generator, scale: float) -> None:
        self._scale = scale
        self.offset = self._innovation(rng)

    def _innovation(self, rng: np.random.Generator) -> NDArray[np.float64]:
        draw = Drift.draw(rng, self._scale)
        return draw.offset

    def step(self, rng: np.random.Generator, dt_s: float) -> None:
        """Advance by ``dt_s`` seconds."""
        a = float(np.exp(-dt_s / DRIFT_TIME_CONSTANT_S))
        self.offset = a * self.offset + np.sqrt(1.0 - a * a) * self._innovation(rng)

    def shift(self, change: NDArray[np.float64]) -> None:
        """Add a change that happened during a trial."""
        self.offset = self.offset + change


def add_noise(frames: NDArray[np.float64], rng: np.random.Generator, scale: float) -> None:
    """Add white sensor noise to (n, 5, 44) frames in place."""
    if scale > 0.0:
        frames += rng.standard_normal(frames.shape) * (NOISE_STD * scale)


def quantise(frames: NDArray[np.float64]) -> NDArray[np.int16]:
    """Round to counts and clip to the 12-bit ADC range, as the BioTac electronics do."""
    if not np.all(np.isfinite(frames)):
        raise SimulatorError("sensor levels are not finite (simulation parameters out of range?)")
    out: NDArray[np.int16] = np.clip(np.rint(frames), 0, ADC_MAX).astype(np.int16)
    return out


@lru_cache(maxsize=1)
def _pac_sos() -> NDArray[np.float64]:
    sos: NDArray[np.float64] = signal.butter(
        2, PAC_BAND_HZ, btype="bandpass", fs=PAC_RATE_HZ, output="sos"
    )
    return sos


def pac_bandpass(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """The PAC channel's analogue band-pass (2nd-order, 10-1040 Hz), causal, along axis -1."""
    out: NDArray[np.float64] = signal.sosfilt(_pac_sos(), x, axis=-1)
    return out
