"""The λ search of Multi-KT: projected subgradient descent on the LOO hinge loss.

Per class, minimise ``Σ_i w_i max(0, r_i − R_i λ)`` (the leave-one-out hinge loss, convex and
piecewise linear in λ) over the ball ``‖λ‖₂ ≤ radius``, from λ = 0 (no transfer), with step
``STEP0/√t`` along the unit subgradient, keeping the best λ seen (docs/method.md section 2).
All classes are searched at once, in compiled loops (numba): :func:`subgradient_solver`
takes the per-class layout (batch Multi-KT with class weights), :func:`shared_problem` poses
and solves the problem of the shared system (no class weights: the online learner and the
batch solve it equals).
"""

# ruff: noqa: RUF002, RUF003 -- maths notation of docs/method.md (Greek)

from collections.abc import Callable
from pathlib import Path

import numba
import numpy as np

from transfer_learner.errors import CompiledKernelError
from transfer_learner.validation import FloatArray

LambdaSolver = Callable[[FloatArray, FloatArray, FloatArray, float], FloatArray]
"""``(r, R, w, radius) -> λ``: minimises the LOO hinge loss ``Σ_n w max(0, r - Rλ)`` per class
over the ball ``‖λ‖ ≤ radius`` (shapes (M, n), (M, n, k), (M, n) -> (M, k))."""
PATIENCE = 5
"""The λ search stops when no class improved its best loss by more than TOL for this many steps."""
TOL = 0.01
STEP0 = 0.5
"""First step of the λ search (``STEP0/sqrt(t)`` along the unit subgradient)."""
FASTMATH = {"reassoc", "contract"}
"""The compiled loops may reorder sums and fuse multiply-adds (SIMD), nothing more: no
assumption that values are finite (inputs are checked before)."""


def compile_kernels() -> None:
    """Compile the learner's loops, the search's and the factor's border
    (:mod:`transfer_learner.factor_update`), or load them from numba's cache beside their
    modules, on a tiny problem, so that no request pays for it: some 20 s of CPU on a 2-core
    machine with nothing cached, about a second once cached. ``make build`` fills the
    install's cache; the learner node calls this before it offers its services."""
    from transfer_learner.factor_update import border

    n, M, K = 3, 2, 2
    Y = -np.ones((n, M))
    Y[0, 0] = Y[1, 1] = 1.0
    P = np.linspace(-1.0, 1.0, n * K).reshape(n, K)
    try:
        shared_problem(np.ones(n), np.ones(n), Y, P, Y, P, np.ones((M, K)), 1.0, 2)
        subgradient_solver(2)(Y.T.copy(), np.ones((M, n, K)), np.ones((M, n)), 1.0)
        border(np.ones(3), np.ones(1), 2.0, np.ones(2), np.zeros((2, 2)), np.zeros((2, 2)),
               np.zeros(2), 1, 0.5)
    except Exception as exc:  # numba reads its cache with pickle: a damaged file raises
        raise CompiledKernelError(
            f"cannot load the learner's compiled loops ({type(exc).__name__}: {exc}); remove "
            "numba's cache files lambda_search.*.nbi/.nbc and factor_update.*.nbi/.nbc (in "
            f"{Path(__file__).parent / '__pycache__'}, or under NUMBA_CACHE_DIR if set) and "
            "start again: they are rebuilt, as by make build") from exc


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
    out: FloatArray = _descend(_f64(r), np.ones_like(r, dtype=np.float64), _f64(R),
                               np.ones((M, k)), _f64(w), float(radius), int(max_iter),
                               STEP0, TOL, PATIENCE)
    return out


def _f64(a: FloatArray) -> FloatArray:
    out: FloatArray = np.ascontiguousarray(a, dtype=np.float64)
    return out


@numba.njit(cache=True, nogil=True)
def _all_zero(x: FloatArray) -> bool:  # pragma: no cover
    """``not np.any(x)`` for a vector; numba compiles this loop in a fraction of the time
    its generic ``np.any`` takes."""
    for value in x:  # noqa: SIM110 -- a loop numba compiles; all() of a generator it may not
        if value != 0.0:
            return False
    return True


@numba.njit(cache=True, nogil=True, fastmath=FASTMATH)
def _margins_into(r: FloatArray, S: FloatArray, A: FloatArray, lam: FloatArray,
                  out: FloatArray) -> None:  # pragma: no cover
    """``out = r − S ∘ (A_m λ_m)``; A is (1, n, k) for the shared layout (one matrix
    product for all classes) or (M, n, k) per class."""
    M, n = r.shape
    if A.shape[0] == 1:
        T = A[0] @ np.ascontiguousarray(lam.T)
        for m in range(M):
            for i in range(n):
                out[m, i] = r[m, i] - S[m, i] * T[i, m]
        return
    for m in range(M):
        for i in range(n):
            acc = 0.0
            for j in range(lam.shape[1]):
                acc += A[m, i, j] * lam[m, j]
            out[m, i] = r[m, i] - S[m, i] * acc


@numba.njit(cache=True, nogil=True, fastmath=FASTMATH)
def _loss_into(margins: FloatArray, S: FloatArray, w: FloatArray, coef: FloatArray,
               loss: FloatArray) -> None:  # pragma: no cover
    """Per class the LOO hinge loss ``Σ w·max(margin, 0)``, and the subgradient weights
    ``w·S`` of the violated samples (0 elsewhere)."""
    M, n = margins.shape
    for m in range(M):
        acc = 0.0
        for i in range(n):
            if margins[m, i] > 0.0:
                coef[m, i] = w[m, i] * S[m, i]
                acc += w[m, i] * margins[m, i]
            else:
                coef[m, i] = 0.0
        loss[m] = acc


@numba.njit(cache=True, nogil=True, fastmath=FASTMATH)
def _step(coef: FloatArray, A: FloatArray, mask: FloatArray, lam: FloatArray, scale: float,
          radius: float) -> None:  # pragma: no cover
    """One projected step of every class: ``λ += scale·g/‖g‖`` with the masked subgradient
    ``g = Σ_i coef_i A_i``, then back onto the ball ``‖λ‖ ≤ radius``."""
    M, k = lam.shape
    if A.shape[0] == 1:
        g = coef @ A[0]
    else:
        g = np.zeros((M, k))
        for m in range(M):
            for i in range(coef.shape[1]):
                for j in range(k):
                    g[m, j] += coef[m, i] * A[m, i, j]
    for m in range(M):
        gn = 0.0
        for j in range(k):
            g[m, j] *= mask[m, j]
            gn += g[m, j] * g[m, j]
        step = scale / max(np.sqrt(gn), 1e-300)
        norm2 = 0.0
        for j in range(k):
            lam[m, j] += step * g[m, j]
            norm2 += lam[m, j] * lam[m, j]
        shrink = max(1.0, np.sqrt(norm2) / radius)
        for j in range(k):
            lam[m, j] /= shrink


@numba.njit(cache=True, nogil=True)
def _descend(r: FloatArray, S: FloatArray, A: FloatArray, mask: FloatArray, w: FloatArray,
             radius: float, max_iter: int, step0: float, tol: float,
             patience: int) -> FloatArray:  # pragma: no cover
    """The loop of :func:`_solve_subgradient` for ``R[m, i, :] = S[m, i]·A[m or 0, i, :]·
    mask[m, :]``, compiled: at an online learner's task sizes numpy's per-call cost, not
    arithmetic, bounded it. λ stays zero where ``mask`` is (its gradient is masked)."""
    M, n = r.shape
    lam = np.zeros((M, mask.shape[1]))
    best = lam.copy()
    margins = r.copy()
    coef = np.empty((M, n))
    best_loss = np.empty(M)
    loss = np.empty(M)
    _loss_into(margins, S, w, coef, best_loss)
    stall = 0
    for t in range(1, max_iter + 1):
        _margins_into(r, S, A, lam, margins)
        _loss_into(margins, S, w, coef, loss)
        significant = improved = False
        for m in range(M):
            if loss[m] < best_loss[m] * (1.0 - tol):
                significant = True
            if loss[m] < best_loss[m] * (1.0 - 1e-12):
                best[m] = lam[m]
                best_loss[m] = loss[m]
                improved = True
        if improved and _all_zero(best_loss):
            break
        stall = 0 if significant else stall + 1
        if stall >= patience:
            break
        _step(coef, A, mask, lam, step0 / np.sqrt(t), radius)
    _margins_into(r, S, A, lam, margins)
    _loss_into(margins, S, w, coef, loss)
    for m in range(M):
        if loss[m] < best_loss[m]:
            best[m] = lam[m]
    return best


def shared_problem(v: FloatArray, diag: FloatArray, MinvY: FloatArray, MinvP: FloatArray,
                   Y: FloatArray, P: FloatArray, mask: FloatArray, radius: float,
                   max_iter: int) -> tuple[FloatArray, ...]:
    """Multi-KT of every class from one shared system (no class weights), compiled.

    Inputs: ``v = M⁻¹1`` (n,), ``diag(M⁻¹)`` (n,), ``M⁻¹Y`` (n, M), ``M⁻¹P`` (n, K), the ±1
    labels Y (n, M), the prior outputs P (n, K) and ``mask`` (M, K), 1 where class m may
    weigh prior j (``max_iter`` 0: λ = 0). Returns ``(alpha (n, M), bias (M,), λ (M, K),
    loo (n, M), loo_loss (M,), loo_loss_zero (M,))`` as in
    :func:`transfer_learner.multikt.fit_multikt_shared`. One call instead of some fifty
    numpy calls, whose fixed cost was most of an online update at the paper's task size.
    """
    out: tuple[FloatArray, ...] = _shared_problem(
        _f64(v), _f64(diag), _f64(MinvY), _f64(MinvP), _f64(Y), _f64(P), _f64(mask),
        float(radius), int(max_iter), STEP0, TOL, PATIENCE)
    return out


@numba.njit(cache=True, nogil=True, fastmath=FASTMATH)
def _shared_problem(v: FloatArray, diag: FloatArray, MinvY: FloatArray, MinvP: FloatArray,
                    Y: FloatArray, P: FloatArray, mask: FloatArray, radius: float,
                    max_iter: int, step0: float, tol: float,
                    patience: int) -> tuple[FloatArray, ...]:  # pragma: no cover
    """:func:`shared_problem`: ``fit_multikt_shared``'s formulas, λ searched over the columns
    some class may weigh."""
    n, M = Y.shape
    K = P.shape[1]
    d = 0.0
    for i in range(n):
        d += v[i]
    b_a = np.zeros(M)
    b_P = np.zeros(K)
    h = np.empty(n)
    hmax = 1e-300
    for i in range(n):
        for m in range(M):
            b_a[m] += v[i] * Y[i, m]
        for j in range(K):
            b_P[j] += v[i] * P[i, j]
        h[i] = diag[i] - v[i] * v[i] / d
        hmax = max(hmax, h[i])
    b_a /= d
    b_P /= d
    hs = np.ones(n)
    valid = np.zeros(n)
    for i in range(n):
        if h[i] > 1e-14 * hmax:
            hs[i] = h[i]
            valid[i] = 1.0
    ncols = 0
    cols = np.empty(K, dtype=np.int64)
    for j in range(K):
        if not _all_zero(mask[:, j]):
            cols[ncols] = j
            ncols += 1
    cols = cols[:ncols]
    Ac = np.empty((1, n, ncols))
    a = np.empty((n, M))
    for i in range(n):
        for c in range(ncols):
            Ac[0, i, c] = MinvP[i, cols[c]] - v[i] * b_P[cols[c]]
        for m in range(M):
            a[i, m] = MinvY[i, m] - v[i] * b_a[m]
    S = np.empty((M, n))
    r = np.empty((M, n))
    w = np.empty((M, n))
    for m in range(M):
        for i in range(n):
            S[m, i] = Y[i, m] / hs[i]
            r[m, i] = S[m, i] * a[i, m]
            w[m, i] = valid[i]
    lam_c = np.zeros((M, ncols))
    if max_iter > 0 and ncols > 0:
        lam_c = _descend(r, S, Ac, np.ascontiguousarray(mask[:, cols]), w, radius, max_iter,
                         step0, tol, patience)
    alpha = a - Ac[0] @ np.ascontiguousarray(lam_c.T)
    bias = b_a.copy()
    lam = np.zeros((M, K))
    for m in range(M):
        for c in range(ncols):
            lam[m, cols[c]] = lam_c[m, c]
            bias[m] -= lam_c[m, c] * b_P[cols[c]]
    # The LOO margin at λ is y·α/h (α = a − Aλ), at λ = 0 it is r.
    loo = np.zeros((n, M))
    loss = np.zeros(M)
    loss0 = np.zeros(M)
    for i in range(n):
        if valid[i] != 0.0:
            for m in range(M):
                q = alpha[i, m] / hs[i]
                loo[i, m] = Y[i, m] - q
                loss[m] += max(Y[i, m] * q, 0.0)
                loss0[m] += max(r[m, i], 0.0)
    return alpha, bias, lam, loo, loss, loss0
