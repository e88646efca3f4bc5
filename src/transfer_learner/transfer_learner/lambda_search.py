"""The λ search of Multi-KT: projected subgradient descent on the LOO hinge loss.

Per class, minimise ``Σ_i w_i max(0, r_i − R_i λ)`` (the leave-one-out hinge loss, convex and
piecewise linear in λ) over the ball ``‖λ‖₂ ≤ radius``, from λ = 0 (no transfer), with step
``STEP0/√t`` along the unit subgradient, keeping the best λ seen (docs/method.md section 2).
All classes are searched at once; :func:`subgradient_solver` takes the per-class layout
(batch Multi-KT), :func:`subgradient_shared` the shared-system layout of the online learner.
"""

# ruff: noqa: RUF002 -- maths notation of docs/method.md (Greek)

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from transfer_learner.validation import FloatArray

LambdaSolver = Callable[[FloatArray, FloatArray, FloatArray, float], FloatArray]
"""``(r, R, w, radius) -> λ``: minimises the LOO hinge loss ``Σ_n w max(0, r - Rλ)`` per class
over the ball ``‖λ‖ ≤ radius`` (shapes (M, n), (M, n, k), (M, n) -> (M, k))."""
PATIENCE = 5
"""The λ search stops when no class improved its best loss by more than TOL for this many steps."""
TOL = 0.01
STEP0 = 0.5
"""First step of the λ search (``STEP0/sqrt(t)`` along the unit subgradient)."""


def hinge(r: FloatArray, R: FloatArray, w: FloatArray, lam: FloatArray) -> FloatArray:
    margins = r - np.matmul(R, lam[:, :, None])[:, :, 0]
    out: FloatArray = np.sum(w * np.maximum(margins, 0.0), axis=1)
    return out


def subgradient_solver(max_iter: int) -> LambdaSolver:
    """The library's λ solver with an iteration budget (see :func:`_solve_subgradient`)."""

    def solve(r: FloatArray, R: FloatArray, w: FloatArray, radius: float) -> FloatArray:
        return _solve_subgradient(r, R, w, radius, max_iter)

    return solve


def _solve_subgradient(
    r: FloatArray, R: FloatArray, w: FloatArray, radius: float, max_iter: int
) -> FloatArray:
    """Projected normalised subgradient descent from λ = 0, all classes at once; best kept.

    Step ``STEP0/sqrt(t)`` along the unit subgradient, projection onto the ball of
    radius ``radius``. Stops early when every class has zero loss or no class has
    improved its best loss by more than the fraction ``TOL`` for ``PATIENCE`` steps.
    """
    M, _, k = R.shape
    wR = w[:, None, :] * np.transpose(R, (0, 2, 1))  # (M, k, n): gradient weights

    def margins_into(lam: FloatArray, out: FloatArray) -> None:
        np.subtract(r, np.matmul(R, lam[:, :, None])[:, :, 0], out=out)

    return _descend(r, w, (M, k), margins_into,
                    lambda viol: np.matmul(wR, viol[:, :, None])[:, :, 0], radius, max_iter)


def _descend(r: FloatArray, w: FloatArray, shape: tuple[int, int],
             margins_into: Callable[[FloatArray, FloatArray], None],
             gradient_of: Callable[[NDArray[np.bool_]], FloatArray],
             radius: float, max_iter: int) -> FloatArray:
    """The λ search of :func:`_solve_subgradient` given how to write the margins ``r − Rλ``
    (M, n) into a buffer and form the subgradient ``Σ_i w_i viol_i R_i`` (M, k) of the layout
    in use. The (M, n) work goes to preallocated buffers: at small n the search is bound by
    numpy's per-call cost, not by arithmetic."""
    lam = np.zeros(shape)
    best = lam.copy()
    best_loss = np.einsum("mn,mn->m", w, np.maximum(r, 0.0))
    stall = 0
    margins = np.empty_like(r)
    viol = np.empty(r.shape, dtype=bool)
    for t in range(1, max_iter + 1):
        margins_into(lam, margins)
        np.greater(margins, 0.0, out=viol)
        np.maximum(margins, 0.0, out=margins)
        loss = np.einsum("mn,mn->m", w, margins)
        better = loss < best_loss * (1.0 - 1e-12)
        significant = bool(np.any(loss < best_loss * (1.0 - TOL)))
        if better.any():
            np.copyto(best, lam, where=better[:, None])
            np.copyto(best_loss, loss, where=better)
            if not best_loss.any():
                break
        if significant:
            stall = 0
        else:
            stall += 1
            if stall >= PATIENCE:
                break
        g = gradient_of(viol)
        gn = np.sqrt(np.einsum("mk,mk->m", g, g))
        lam += ((STEP0 / np.sqrt(t)) / np.maximum(gn, 1e-300))[:, None] * g
        norm = np.sqrt(np.einsum("mk,mk->m", lam, lam))
        lam /= np.maximum(1.0, norm / radius)[:, None]
    margins_into(lam, margins)
    final = np.einsum("mn,mn->m", w, np.maximum(margins, 0.0))
    better = final < best_loss
    best[better] = lam[better]
    return best


def hinge_shared(r: FloatArray, S: FloatArray, A: FloatArray, w: FloatArray,
                 lam: FloatArray) -> FloatArray:
    out: FloatArray = np.sum(w * np.maximum(r - S * (lam @ A.T), 0.0), axis=1)
    return out


def subgradient_shared(r: FloatArray, S: FloatArray, A: FloatArray, mask: FloatArray,
                       w: FloatArray, radius: float, max_iter: int) -> FloatArray:
    """:func:`_solve_subgradient` for ``R[m, i, :] = S[m, i]·A[i, :]·mask[m, :]`` (dense λ).

    The same steps, projections and stopping rule, with λ dense over all priors (zero off
    each class's usable candidates): the margins ``r − S ∘ (λ Aᵀ)`` and the subgradients
    ``(w ∘ viol ∘ S) A`` are one matrix product each.
    """
    wS = w * S
    At = np.ascontiguousarray(A.T)
    LA = np.empty_like(r)
    G = np.empty_like(r)

    def margins_into(lam: FloatArray, out: FloatArray) -> None:
        np.matmul(lam, At, out=LA)
        np.multiply(S, LA, out=out)
        np.subtract(r, out, out=out)

    def gradient_of(viol: NDArray[np.bool_]) -> FloatArray:
        np.multiply(wS, viol, out=G)
        out: FloatArray = (G @ A) * mask
        return out

    return _descend(r, w, mask.shape, margins_into, gradient_of, radius, max_iter)
