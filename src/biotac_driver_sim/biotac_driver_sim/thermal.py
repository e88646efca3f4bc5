"""Heat exchange between the heated fingertip and the touched object (TDC, TAC).

Two semi-infinite bodies in contact settle at an interface temperature weighted by their
thermal effusivities, so the heat drawn from the finger scales with
e_obj / (e_obj + e_skin): metal draws much, foam almost none. TDC (the core
temperature) falls slowly towards the new equilibrium; TAC (the band-passed heat flow)
jumps at contact and decays.
"""

from __future__ import annotations

from typing import Final

import numpy as np
from numpy.typing import NDArray

SKIN_EFFUSIVITY: Final[float] = 1000.0
TDC_COUNTS_PER_K: Final[float] = 4.0
TAC_COUNTS_PER_K: Final[float] = 15.0
TDC_TIME_CONSTANT_S: Final[float] = 6.0
TAC_TIME_CONSTANT_S: Final[float] = 0.4
ROUGHNESS_CONTACT_UM: Final[float] = 30.0


def contact_factor(effusivity: float, roughness_um: float) -> float:
    """Share of the finger-object temperature difference the skin sees, reduced for rough
    surfaces whose real contact area is small."""
    return effusivity / (effusivity + SKIN_EFFUSIVITY) / (1.0 + roughness_um / ROUGHNESS_CONTACT_UM)


def thermal_deltas(
    factor: float, delta_t_k: float, time_since_contact_s: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(TDC change, TAC change) in counts per frame for a contact that began
    ``time_since_contact_s`` ago, with the finger ``delta_t_k`` warmer than the object."""
    t = np.maximum(time_since_contact_s, 0.0)
    drive = factor * delta_t_k
    tdc = -TDC_COUNTS_PER_K * drive * (1.0 - np.exp(-t / TDC_TIME_CONSTANT_S))
    tac = TAC_COUNTS_PER_K * drive * np.exp(-t / TAC_TIME_CONSTANT_S)
    return tdc, tac
