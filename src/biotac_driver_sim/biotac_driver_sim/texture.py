"""Surface height under a sliding fingertip, from an object's spatial spectrum.

The height is built in space, then read at the fingertip's position x(t); that is what
makes the vibration frequency f = v/λ (and lets a finger that strokes back and forth
retrace the same bumps). Two spatially filtered versions are returned: the fine one the
skin picks up as vibration (PAC) and the coarse one averaged over the contact patch,
which modulates the normal force (electrodes, PDC). The fine one can also be averaged
over the patch's width across the slide (``patch_averaging``, an experimental option of
the flat-slide protocol, :func:`across_patch_transfer`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Final

import numpy as np
from numpy.typing import NDArray
from scipy import fft

from biotac_driver_sim.objects import Surface

SKIN_RIDGE_MM: Final[float] = 0.03
"""Length scale of the skin's spatial low-pass for vibration pickup (fingerprint-like)."""
ROUGHNESS_BAND_PER_MM: Final[tuple[float, float]] = (1.0 / 20.0, 1.0 / 0.01)
"""Spatial-frequency band over which ``roughness_um`` is the RMS height."""
CONFORM_MM_PER_COMPLIANCE: Final[float] = 0.05
"""A compliant surface conforms to the skin and smooths asperities shorter than about
this length per mm/N of compliance, before they can deflect the skin."""
PATCH_CORRELATION_MM: Final[float] = 4.0
MAX_GRID: Final[int] = 1 << 16
MIN_PERIOD_SCALE: Final[float] = 0.1


@dataclass(frozen=True)
class PathTexture:
    """Height along the path, in micrometres, at every sample of x(t)."""

    fine_um: NDArray[np.float64]
    coarse_um: NDArray[np.float64]


def effective_periods_mm(surface: Surface, direction_cos: float) -> NDArray[np.float64]:
    """Dominant periods seen along the slide direction.

    An ideal grating (anisotropy 1) crossed at angle θ to its normal shows the period
    λ/|cos θ|; an isotropic texture (anisotropy 0) shows λ whatever the direction.
    """
    a = surface.anisotropy
    scale = max(1.0 - a + a * abs(direction_cos), MIN_PERIOD_SCALE)
    return np.array([c.period_mm for c in surface.components]) / scale


@lru_cache(maxsize=256)
def _psd_norm(slope: float, corr_mm: float) -> float:
    """1 / ∫ shape(k) dk over the roughness band, so the RMS height equals roughness_um."""
    k = np.geomspace(*ROUGHNESS_BAND_PER_MM, 4000)
    shape = (1.0 + (2.0 * np.pi * k * corr_mm) ** 2) ** (-slope / 2.0)
    return float(1.0 / np.trapezoid(shape, k))


def sample_texture(
    surface: Surface,
    x_mm: NDArray[np.float64],
    rng: np.random.Generator,
    *,
    direction_cos: float,
    contact_radius_mm: float,
    compliance_mm_per_n: float,
    dx_mm: float,
    patch_averaging: bool = False,
) -> PathTexture:
    """Height of one random patch of ``surface`` read along the path ``x_mm``.

    ``dx_mm`` is the spatial grid step (choose about half the distance travelled per
    sample at full speed, so the grid resolves everything the sampling rate can show).
    ``patch_averaging``: the fine height averaged across the slide over the contact patch
    (:func:`across_patch_transfer`; off, a point pickup as shipped). It draws nothing.
    """
    lo, hi = float(x_mm.min()), float(x_mm.max())
    n = int(np.ceil((hi - lo) / dx_mm)) + 4
    if n > MAX_GRID:
        dx_mm = (hi - lo) / (MAX_GRID - 4)
        n = MAX_GRID
    n = fft.next_fast_len(n, real=True)
    grid = lo - 2.0 * dx_mm + dx_mm * np.arange(n)
    k: NDArray[np.float64] = np.fft.rfftfreq(n, d=dx_mm).astype(np.float64)
    conform_mm = CONFORM_MM_PER_COMPLIANCE * compliance_mm_per_n
    h_fine = _fine_filter(k, conform_mm)
    h_coarse = 1.0 / (1.0 + (k * contact_radius_mm) ** 2)

    fine = np.zeros(n)
    coarse = np.zeros(n)
    if surface.roughness_um > 0.0:
        shape = (1.0 + (2.0 * np.pi * k * surface.correlation_length_mm) ** 2) ** (
            -surface.spectral_slope / 2.0
        )
        shape[0] = 0.0
        density = surface.roughness_um**2 * _psd_norm(
            surface.spectral_slope, surface.correlation_length_mm
        ) * shape
        dk = 1.0 / (n * dx_mm)
        spectrum = (n / 2.0) * np.sqrt(density * dk) * (
            rng.standard_normal(k.size) + 1j * rng.standard_normal(k.size)
        )
        fine = fft.irfft(spectrum * h_fine, n=n)
        if patch_averaging:
            fine *= broadband_patch_factor(surface.spectral_slope,
                                           surface.correlation_length_mm, contact_radius_mm)
        coarse = fft.irfft(spectrum * h_coarse, n=n)

    if surface.patchiness > 0.0:
        envelope = _patch_envelope(surface.patchiness, k, n, rng)
        fine *= envelope
        coarse *= envelope
    else:
        envelope = np.ones(n)

    fine_path = np.interp(x_mm, grid, fine)
    coarse_path = np.interp(x_mm, grid, coarse)
    if surface.components:
        periods = effective_periods_mm(surface, direction_cos)
        amps = np.array([c.amplitude_um for c in surface.components])
        phases = rng.uniform(0.0, 2.0 * np.pi, periods.size)
        env_path = np.interp(x_mm, grid, envelope)
        across = (across_patch_transfer(across_wavenumbers_per_mm(surface, direction_cos)
                                        * contact_radius_mm)
                  if patch_averaging else np.ones(periods.size))
        for period, amp, phase, gain in zip(periods, amps, phases, across, strict=True):
            wave = np.sin((2.0 * np.pi / period) * x_mm + phase) * (amp * env_path)
            kc = 1.0 / period
            fine_path += wave * (float(_fine_filter(np.array(kc), conform_mm)) * float(gain))
            coarse_path += wave / (1.0 + (kc * contact_radius_mm) ** 2)
    return PathTexture(fine_um=fine_path, coarse_um=coarse_path)


def across_patch_transfer(ka: NDArray[np.float64]) -> NDArray[np.float64]:
    """Transfer function, at ``ka`` = wavenumber (cycles/mm) x patch radius, of the average
    across the slide over a Hertz patch.

    Why across only: the fluid sees the fine height weighted by the contact pressure over
    the patch. Across the slide the strips of a 2-D patch read different profiles at the
    same time, so they average; along it each strip reads the same profile at a delay, a
    moving average whose cut-off (about 1/a) leaves nothing of the 18-141 Hz band — that
    part is the coarse channel (the patch-averaged force). The vibration the fine channel
    stands for arises where the skin meets the asperities, at the patch's leading edge:
    point-like along the slide (its spectrum kept), a line of the patch's width across it.
    So a 2-D patch sliding in 1-D averages the fine height in one dimension: a broadband
    roughness of correlation length L << a falls as sqrt(L/a) in RMS
    (:func:`broadband_patch_factor`), not as the area ratio L/a a patch at rest would give.
    The weight across is the Hertz pressure integrated along the slide, ``1 - y²/a²`` on
    ``|y| < a``, whose transform is ``3(sin u - u cos u)/u³`` at ``u = 2π·k·a``.
    """
    u = 2.0 * np.pi * np.abs(np.asarray(ka, dtype=np.float64))
    small = u < 1e-3
    safe = np.where(small, 1.0, u)
    out: NDArray[np.float64] = np.where(
        small, 1.0 - u**2 / 10.0, 3.0 * (np.sin(safe) - safe * np.cos(safe)) / safe**3)
    return out


def broadband_patch_factor(slope: float, corr_mm: float, radius_mm: float) -> float:
    """RMS of the random roughness averaged across the patch over its RMS at a point.

    The roughness is isotropic, so across the slide it has the spectrum it has along it:
    the averaged power is that spectrum times :func:`across_patch_transfer` squared. For
    a correlation length much shorter than the patch this is ``sqrt(∫C dy · ∫w² dy)``
    (``C`` the height's correlation, ``w`` the weight: ``3/(5a)``), about
    ``sqrt(1.2·L/a)`` for a spectral slope of 2 (``∫C = 2L``), a little less where the
    patch's pass band reaches the roughness band's longest wavelength (20 mm); 1 for a
    patch much smaller than ``L``. A larger patch (a softer sample, a harder press) picks
    up less."""
    k = np.geomspace(*ROUGHNESS_BAND_PER_MM, 4000)
    shape = (1.0 + (2.0 * np.pi * k * corr_mm) ** 2) ** (-slope / 2.0)
    across = across_patch_transfer(k * radius_mm)
    return float(np.sqrt(np.trapezoid(shape * across**2, k) / np.trapezoid(shape, k)))


def across_wavenumbers_per_mm(surface: Surface, direction_cos: float) -> NDArray[np.float64]:
    """Wavenumbers across the slide of the sinusoidal components (cycles/mm).

    A grating (anisotropy 1) whose normal is at θ to the slide varies across it as
    ``|sin θ|/λ``; an isotropic structure (anisotropy 0) as ``1/λ`` in every direction;
    between, as :func:`effective_periods_mm` interpolates along the slide. A component is
    the same at every point of the patch up to its phase, so it is averaged coherently:
    :func:`across_patch_transfer` at this wavenumber (a long period passes, a short one
    across the slide is averaged out)."""
    a = surface.anisotropy
    sin = math.sqrt(max(1.0 - direction_cos**2, 0.0))
    return np.array([(1.0 - a + a * sin) / c.period_mm for c in surface.components])


def _fine_filter(k: NDArray[np.float64], conform_mm: float) -> NDArray[np.float64]:
    """Spatial low-pass of vibration pickup: skin ridges and surface conformation."""
    out: NDArray[np.float64] = 1.0 / np.sqrt(
        (1.0 + (2.0 * np.pi * k * SKIN_RIDGE_MM) ** 2) * (1.0 + (2.0 * np.pi * k * conform_mm) ** 2)
    )
    return out


def _patch_envelope(
    patchiness: float, k: NDArray[np.float64], n: int, rng: np.random.Generator
) -> NDArray[np.float64]:
    """Log-normal amplitude envelope: which region is touched (per trial) and how the
    texture amplitude changes along the path (correlation length PATCH_CORRELATION_MM)."""
    spectrum = np.exp(-((k * PATCH_CORRELATION_MM) ** 2)) * (
        rng.standard_normal(k.size) + 1j * rng.standard_normal(k.size)
    )
    spectrum[0] = 0.0
    field = fft.irfft(spectrum, n=n)
    std = float(field.std())
    field = field / std if std > 0.0 else np.zeros(n)
    region = rng.standard_normal()
    z = 0.8 * region + 0.6 * field
    envelope: NDArray[np.float64] = np.exp(patchiness * z - 0.5 * patchiness**2)
    return envelope
