"""One sample's border of the task learner's factor and products, in one compiled loop.

The exact learner (:mod:`transfer_learner.hybrid`) grows ``M = L Lᵀ`` by one row per
sample: ``l = L⁻¹k``, ``δ² = κ − lᵀl`` (``κ = k(x, x) + 1/C``), ``u = L⁻ᵀl = M⁻¹k``, then
``w = (b − lᵀW)/δ``, ``Z += t wᵀ`` with ``t = −u/δ``, a new row ``w/δ`` of Z, ``diag(M⁻¹)
+= t²`` and a new entry ``1/δ²``. At the paper's task size (n ≤ 120, 23 columns) these are
some ten small numpy and BLAS calls whose fixed cost exceeds their arithmetic: one compiled
loop does them all. It reads the packed rows of L in memory order (both substitutions walk
row by row) and may reorder sums for SIMD (the λ search's ``FASTMATH``), so it stays faster
than BLAS's packed solves at a thousand samples too.
"""

# ruff: noqa: RUF002, RUF003 -- maths notation of the hybrid module (Greek)

import numba
import numpy as np

from transfer_learner.lambda_search import FASTMATH
from transfer_learner.validation import FloatArray


@numba.njit(cache=True, nogil=True, fastmath=FASTMATH)
def border(chol: FloatArray, k: FloatArray, kappa: float, brow: FloatArray, W: FloatArray,
           Z: FloatArray, diag: FloatArray, n: int, floor: float) -> bool:  # pragma: no cover
    """Border the first n rows of the packed factor ``chol`` (row i of L at offset
    i(i+1)/2), of W, Z (their first ``len(brow)`` columns) and ``diag`` with sample n, in
    place; False, with nothing written, when ``δ²`` is below ``floor`` (the guard)."""
    r = brow.shape[0]
    lk = np.empty(n)
    for i in range(n):
        off = i * (i + 1) // 2
        s = k[i]
        for j in range(i):
            s -= chol[off + j] * lk[j]
        lk[i] = s / chol[off + i]
    d2 = kappa
    for i in range(n):
        d2 -= lk[i] * lk[i]
    if not d2 >= floor:
        return False
    u = lk.copy()
    for i in range(n - 1, -1, -1):  # Lᵀ u = lk, row i of L at a time (contiguous in chol)
        off = i * (i + 1) // 2
        ui = u[i] / chol[off + i]
        u[i] = ui
        row, head = chol[off : off + i], u[:i]  # views: the loop below then vectorises
        for j in range(i):
            head[j] -= row[j] * ui
    delta = np.sqrt(d2)
    off = n * (n + 1) // 2
    for i in range(n):
        chol[off + i] = lk[i]
    chol[off + n] = delta
    w = brow.copy()
    for i in range(n):  # w = (b − lᵀW)/δ, W a row at a time
        for c in range(r):
            w[c] -= lk[i] * W[i, c]
    w /= delta
    for i in range(n):
        t = -u[i] / delta
        for c in range(r):
            Z[i, c] += t * w[c]
        diag[i] += t * t
    for c in range(r):
        Z[n, c] = w[c] / delta
        W[n, c] = w[c]
    diag[n] = 1.0 / d2
    return True
