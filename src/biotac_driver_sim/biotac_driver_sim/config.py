"""Settings of trial synthesis: what varies from trial to trial and by how much.

Ranges are uniform sampling intervals of the per-trial exploration parameters. They are
validated on construction so a bad value fails where it is set, with its name and range
in the message, instead of producing NaN deep inside the synthesis.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Final

from tactile_common.layout import FRAME_RATE_HZ

from biotac_driver_sim.errors import ConfigError

_RANGE_LIMITS: Final[dict[str, tuple[float, float]]] = {
    "speed_range_m_s": (0.002, 0.2),
    "sliding_force_range_n": (0.05, 5.0),
    "holding_force_range_n": (0.05, 5.0),
    "stroke_length_range_m": (0.002, 0.05),
}
_SCALAR_LIMITS: Final[dict[str, tuple[float, float]]] = {
    "sliding_duration_s": (0.2, 60.0),
    "noise_scale": (0.0, 10.0),
    "drift_scale": (0.0, 10.0),
    "pac_gain": (0.0, 100.0),
}


def check_number(name: str, value: object, low: float, high: float) -> float:
    """``value`` as a float if it is a finite number (not a bool) in [low, high]; else a
    ConfigError naming ``name`` and the range (the simulator's settings all check so)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{name} must be a number, got {value!r}")
    if not math.isfinite(value) or not low <= value <= high:
        raise ConfigError(f"{name} must be in [{low:g}, {high:g}], got {value!r}")
    return float(value)


@dataclass(frozen=True)
class SynthesisConfig:
    """How trials are generated (validated on construction)."""

    sliding_duration_s: float = 3.0
    """The trial window the features see (the paper: 3 s)."""
    speed_range_m_s: tuple[float, float] = (0.018, 0.026)
    """Sliding speed on the stroke's plateau, drawn per trial."""
    sliding_force_range_n: tuple[float, float] = (0.4, 0.7)
    """Normal force of the sliding fingers, drawn per trial."""
    holding_force_range_n: tuple[float, float] = (0.8, 1.8)
    """Grip force of the holding fingers, drawn per trial."""
    stroke_length_range_m: tuple[float, float] = (0.008, 0.016)
    """Length of the back-and-forth stroke path, drawn per trial."""
    n_sliding: int = 2
    """How many fingers slide (the others hold the object)."""
    noise_scale: float = 1.0
    """Scale of the sensor noise (1 = nominal)."""
    drift_scale: float = 1.0
    """Scale of the per-trial drift, which comes from the trial's own generator."""
    pac_gain: float = 1.0
    """Scale of the texture-vibration gain."""
    hand_seed: int = 0
    """The physical set of five BioTacs (resting baselines, electrode gains), fixed for a
    hand like real sensors."""

    def __post_init__(self) -> None:
        for name, (low, high) in _SCALAR_LIMITS.items():
            check_number(name, getattr(self, name), low, high)
        for name, (low, high) in _RANGE_LIMITS.items():
            value = getattr(self, name)
            if (
                not isinstance(value, tuple | list)
                or len(value) != 2
                or any(isinstance(v, bool) or not isinstance(v, int | float) for v in value)
            ):
                raise ConfigError(f"{name} must be a pair (low, high) of numbers, got {value!r}")
            lo, hi = float(value[0]), float(value[1])
            if not (math.isfinite(lo) and math.isfinite(hi) and low <= lo <= hi <= high):
                raise ConfigError(
                    f"{name} must satisfy {low:g} <= low <= high <= {high:g}, got {value!r}"
                )
            object.__setattr__(self, name, (lo, hi))
        for name, low, high in (("n_sliding", 1, 4), ("hand_seed", 0, 2**63 - 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
                raise ConfigError(f"{name} must be an integer in [{low}, {high}], got {value!r}")

    @property
    def n_frames(self) -> int:
        """Frames in the sliding window at 100 Hz."""
        return round(self.sliding_duration_s * FRAME_RATE_HZ)

    def replace(self, **changes: Any) -> SynthesisConfig:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any]) -> SynthesisConfig:
        """Build from a mapping (e.g. parsed YAML), refusing unknown keys by name."""
        if not isinstance(data, Mapping):
            raise ConfigError(f"synthesis settings must be a mapping, got {type(data).__name__}")
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(str(k) for k in data if k not in known)
        if unknown:
            raise ConfigError(
                f"unknown synthesis setting(s) {unknown}; known: {', '.join(sorted(known))}"
            )
        values: dict[str, Any] = {
            k: tuple(v) if isinstance(v, list) else v for k, v in data.items()
        }
        return cls(**values)
