# ruff: noqa: RUF002 -- maths notation of docs/method.md (X, Y, C, Greek)

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import Bounds, LinearConstraint, NonlinearConstraint, minimize
from transfer_learner.errors import ConfigError, ShapeError
from transfer_learner.kernels import Kernel
from transfer_learner.lssvm import LSSVMClassifier, LSSVMGridSearch, LSSVMModel, one_vs_all_targets
from transfer_learner.multikt import (
    MultiKTClassifier,
    MultiKTConfig,
    balance_weights,
    fit_multikt,
    preselect,
)
from transfer_learner.priors import PriorBank


def slsqp_solver(r, R, w, radius):
    """Reference λ solver: the LOO hinge problem as an LP over the ball (slacks s ≥ 0,
    s ≥ r - Rλ), per class with SLSQP; slow but precise, to check the library's solver."""
    M, n, k = R.shape
    out = np.zeros((M, k))

    def hinge(c, lam):
        return float(np.sum(w[c] * np.maximum(r[c] - R[c] @ lam, 0.0)))

    for c in range(M):
        if hinge(c, np.zeros(k)) == 0.0:
            continue
        cost = np.concatenate([np.zeros(k), w[c]])
        res = minimize(
            lambda z, cost=cost: float(cost @ z), np.concatenate([np.zeros(k),
                                                                    np.maximum(r[c], 0.0)]),
            jac=lambda z, cost=cost: cost, method="SLSQP",
            bounds=Bounds(np.concatenate([np.full(k, -np.inf), np.zeros(n)]),
                          np.full(k + n, np.inf)),
            constraints=[LinearConstraint(np.hstack([R[c], np.eye(n)]), r[c], np.inf),
                         NonlinearConstraint(lambda z: np.array([radius**2 - z[:k] @ z[:k]]),
                                             0.0, np.inf)],
            options={"maxiter": 500, "ftol": 1e-12},
        )
        lam = np.asarray(res.x[:k], dtype=np.float64)
        lam /= max(1.0, float(np.linalg.norm(lam)) / radius)
        if hinge(c, lam) <= hinge(c, np.zeros(k)):
            out[c] = lam
    return out


def weighted_biased_solve(omega, y, P_lam, C, zeta):
    """Solve [Ω + diag(1/(Cζ)), 1; 1ᵀ, 0][α; b] = [y − Pλ; 0] directly."""
    n = omega.shape[0]
    G = np.zeros((n + 1, n + 1))
    G[:n, :n] = omega + np.diag(1.0 / (C * zeta))
    G[:n, n] = 1.0
    G[n, :n] = 1.0
    sol = np.linalg.solve(G, np.concatenate([y - P_lam, [0.0]]))
    return sol[:n], sol[n]


def test_lambda_zero_equals_plain_lssvm():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(24, 3))
    y = rng.integers(0, 4, 24)
    Y = one_vs_all_targets(y, 4)
    P = rng.normal(size=(24, 5))
    omega = Kernel("rbf", 0.5)(X)
    plain = LSSVMClassifier(gamma=0.5, C=3.0).fit(X, y).model_
    sol = fit_multikt(omega, Y, P, 3.0, MultiKTConfig(optimize_lambda=False, class_balance=False))
    assert np.max(np.abs(sol.alpha - plain.alpha)) < 1e-10
    assert np.max(np.abs(sol.bias - plain.bias)) < 1e-10
    # With class balance, λ = 0 is the weighted LS-SVM, solved here independently.
    bal = fit_multikt(omega, Y, P, 3.0, MultiKTConfig(optimize_lambda=False))
    zeta = balance_weights(Y)
    for c in range(4):
        alpha, b = weighted_biased_solve(omega, Y[:, c], np.zeros(24), 3.0, zeta[c])
        assert np.allclose(bal.alpha[:, c], alpha, atol=1e-10)
        assert bal.bias[c] == pytest.approx(b, abs=1e-10)
    assert np.all(bal.lam == 0.0)


def test_fixed_lambda_without_class_weights_equals_the_shared_solve():
    """A fixed λ (or a caller's solver) takes the per-class path even without class weights:
    at the shared solve's own λ it gives the shared solve's model."""
    rng = np.random.default_rng(3)
    X = rng.normal(size=(20, 3))
    Y = one_vs_all_targets(rng.integers(0, 3, 20), 3)
    P = rng.normal(size=(20, 4))
    cfg = MultiKTConfig(class_balance=False, top_k=None, min_prior_auc=None, min_prior_z=None)
    shared = fit_multikt(Kernel("rbf", 0.5)(X), Y, P, 2.0, cfg)
    fixed = fit_multikt(Kernel("rbf", 0.5)(X), Y, P, 2.0, cfg,
                        fixed_lambda=shared.lambda_dense(4))
    assert np.allclose(fixed.alpha, shared.alpha, atol=1e-10)
    assert np.allclose(fixed.bias, shared.bias, atol=1e-10)
    assert np.allclose(fixed.loo, shared.loo, atol=1e-10)


@pytest.mark.parametrize("seed", range(5))
def test_the_search_gives_the_same_lambda_in_both_layouts(seed):
    """The compiled λ search runs on the per-class tensors (a caller's solver forces that path)
    and on the shared system's factors: without class weights both pose the same problem,
    so the same steps must find the same λ and losses, with priors some class may not weigh."""
    from transfer_learner.lambda_search import subgradient_solver

    rng = np.random.default_rng(seed)
    n, M, K = 30, 4, 5
    X = rng.normal(size=(n, 3))
    Y = one_vs_all_targets(rng.integers(0, M, n), M)
    P = rng.normal(size=(n, K)) + 0.8 * Y[:, [0, 1, 2, 3, 0]]
    eligible = np.array([True, True, False, True, True])
    cfg = MultiKTConfig(class_balance=False, radius=0.5, top_k=3, min_prior_auc=None,
                        min_prior_z=None)
    omega = Kernel("rbf", 0.5)(X)
    shared = fit_multikt(omega, Y, P, 2.0, cfg, eligible)
    per_class = fit_multikt(omega, Y, P, 2.0, cfg, eligible, solver=subgradient_solver(50))
    assert np.abs(shared.lambda_dense(K)).max() > 1e-3  # the priors are weighed
    assert np.array_equal(shared.candidates, per_class.candidates)
    assert np.allclose(shared.lambda_dense(K), per_class.lambda_dense(K), atol=1e-12)
    assert np.allclose(shared.alpha, per_class.alpha, atol=1e-10)
    assert np.allclose(shared.loo_loss, per_class.loo_loss, atol=1e-10)
    assert np.allclose(shared.loo_loss_zero, per_class.loo_loss_zero, atol=1e-10)


def test_a_damaged_kernel_cache_is_a_clear_start_up_error(monkeypatch):
    """numba reads its cache with pickle; a damaged file must stop the learner with a message
    that names the files to remove, not with a bare unpickling traceback."""
    import pickle

    from transfer_learner.errors import CompiledKernelError

    from transfer_learner import lambda_search

    def damaged(*_args):
        raise pickle.UnpicklingError("invalid load key, '\\xf0'.")

    monkeypatch.setattr(lambda_search, "shared_problem", damaged)
    with pytest.raises(CompiledKernelError, match=r"UnpicklingError.*lambda_search\.\*\.nbi"):
        lambda_search.compile_kernels()


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(3, 12), K=st.integers(1, 4),
       C=st.floats(0.1, 50.0))
def test_biased_loo_equals_brute_force(seed, n, K, C):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 2))
    y = np.where(np.arange(n) < max(1, n // 3), 1.0, -1.0)
    Y = np.column_stack([y, -y])
    P = rng.normal(size=(n, K))
    lam = rng.normal(size=(2, K))
    lam /= np.maximum(1.0, np.linalg.norm(lam, axis=1, keepdims=True))
    k = Kernel("rbf", 0.7)
    sol = fit_multikt(k(X), Y, P, C, MultiKTConfig(), fixed_lambda=lam)
    zeta = balance_weights(Y)
    for c in range(2):
        for i in range(n):
            keep = np.arange(n) != i
            # Left-out refit keeps the weights ζ the full problem gave each sample.
            alpha, b = weighted_biased_solve(
                k(X[keep]), Y[keep, c], P[keep] @ lam[c], C, zeta[c, keep]
            )
            out = P[i] @ lam[c] + k(X[i : i + 1], X[keep])[0] @ alpha + b
            assert abs(sol.loo[i, c] - out) < 1e-8


def test_relevant_priors_get_the_weight(prior_world, blobs):
    bank, centres = prior_world["bank"], prior_world["centres"]
    match = [1, 3, 5, 7]
    hits, weights, shares = [], [], []
    for seed in range(5):
        rng = np.random.default_rng(seed)
        for t in (1, 2):
            Xn, yn = blobs(centres[match], t, rng, prefix="n")
            lam = MultiKTClassifier(bank).fit(Xn, yn).lambda_
            for i, j in enumerate(match):
                hits.append(int(np.argmax(lam[i])) == j)
                weights.append(lam[i, j])
                shares.append(lam[i, j] ** 2 / np.sum(lam[i] ** 2))
    assert np.mean(hits) >= 0.9
    assert np.mean(weights) >= 0.7
    assert np.mean(shares) >= 0.55


def _shuffled_world(seed, blobs):
    rng = np.random.default_rng(seed)
    centres = rng.normal(size=(16, 6)) * 2.5
    Xp, yp = blobs(centres[:10], 30, rng, prefix="p")
    bank = PriorBank([LSSVMGridSearch().fit(Xp, rng.permutation(yp)).model_])
    Xn, yn = blobs(centres[10:16], 2, rng, prefix="n")
    Xt, yt = blobs(centres[10:16], 30, rng, prefix="n")
    return bank, Xn, yn, Xt, yt


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_shuffled_label_priors_get_no_weight(seed, blobs):
    bank, Xn, yn, Xt, yt = _shuffled_world(seed, blobs)
    auc, _ = bank.loo_auc()
    assert np.all(auc < 0.8)  # the priors' own exact LOO shows they learned nothing
    guarded = MultiKTClassifier(bank).fit(Xn, yn)
    none = MultiKTClassifier(bank, config=MultiKTConfig(optimize_lambda=False)).fit(Xn, yn)
    assert np.max(np.linalg.norm(guarded.lambda_, axis=1)) <= 0.1
    assert np.mean(guarded.predict(Xt) == yt) >= np.mean(none.predict(Xt) == yt)


def test_without_the_reliability_guard_noise_priors_are_used(blobs):
    # Why the guard exists: the paper's LOO criterion alone fits λ to noise priors.
    norms = []
    for seed in range(4):
        bank, Xn, yn, _, _ = _shuffled_world(seed, blobs)
        cfg = MultiKTConfig(min_prior_auc=None, min_prior_z=None)
        lam = MultiKTClassifier(bank, config=cfg).fit(Xn, yn).lambda_
        norms.append(np.linalg.norm(lam, axis=1))
    assert np.mean(norms) > 0.5


def test_subgradient_reaches_the_convex_optimum(prior_world, blobs):
    bank, centres = prior_world["bank"], prior_world["new_centres"]
    rng = np.random.default_rng(7)
    for t in (1, 3):
        Xn, yn = blobs(centres, t, rng, prefix="n")
        Y = one_vs_all_targets(np.unique(yn, return_inverse=True)[1], len(centres))
        k = bank.groups[0].kernel
        args = (k(Xn), Y, bank.decision_function(Xn), 10.0)
        sg = fit_multikt(*args, MultiKTConfig())
        exact = fit_multikt(*args, MultiKTConfig(), solver=slsqp_solver)
        assert np.all(sg.loo_loss <= sg.loo_loss_zero + 1e-12)  # λ = 0 is kept if best
        assert sg.loo_loss.sum() <= 1.01 * exact.loo_loss.sum() + 1e-9
        assert np.all(np.linalg.norm(sg.lam, axis=1) <= 1.0 + 1e-12)
        # A smaller iteration budget trades loss for time, never beyond λ = 0's loss.
        coarse = fit_multikt(*args, MultiKTConfig(max_iter=1)).loo_loss.sum()
        assert sg.loo_loss.sum() <= coarse <= sg.loo_loss_zero.sum() + 1e-12


def test_preselection_finds_the_relevant_prior_among_thousands(prior_world, blobs):
    bank, centres = prior_world["bank"], prior_world["centres"]
    real = bank.groups[0]
    rng = np.random.default_rng(3)
    n_noise = 3000
    noise = LSSVMModel(
        real.kernel, real.C, real.support, rng.normal(size=(real.support.shape[0], n_noise)) * 0.01,
        rng.normal(size=n_noise) * 0.1 - 0.9, tuple(f"noise{i}" for i in range(n_noise)),
    )
    big = PriorBank([noise, real])
    match = [1, 3, 5, 7]
    Xn, yn = blobs(centres[match], 1, rng, prefix="n")
    cfg = MultiKTConfig(top_k=20)
    fitted = MultiKTClassifier(big, config=cfg).fit(Xn, yn)
    cand = fitted.solution_.candidates
    lam = fitted.lambda_
    for i, j in enumerate(match):
        assert n_noise + j in cand[i]
        assert lam[i, n_noise + j] > 0.3
    exhaustive = MultiKTClassifier(bank).fit(Xn, yn)
    Xt, yt = blobs(centres[match], 30, rng, prefix="n")
    acc_big = np.mean(fitted.predict(Xt) == yt)
    assert acc_big >= np.mean(exhaustive.predict(Xt) == yt) - 0.02


def test_eligibility_mask_and_top_k():
    rng = np.random.default_rng(0)
    Y = one_vs_all_targets(np.array([0, 1, 2, 0]), 3)
    P = np.column_stack([Y[:, 0] * 0.9, np.full(4, -1.0), rng.normal(size=4) * 0.01])
    zeta = balance_weights(Y)
    _, usable2 = preselect(P, Y, zeta, None, eligible=np.array([False, True, True]))
    assert not usable2[:, 0].any()
    assert usable2[:, 1:].all()
    cand3, _ = preselect(P, Y, zeta, 1)
    assert cand3.shape == (3, 1)
    assert cand3[0, 0] == 0


def test_one_sample_per_class_and_degenerate_problems_stay_finite(prior_world):
    bank = prior_world["bank"]
    k = bank.groups[0].kernel
    cases = []
    x = prior_world["new_centres"]
    cases.append((x, np.eye(len(x)) * 2 - 1))  # t = 1: one lone positive per class
    dup = np.vstack([x[:1], x[:1], x[:1]])
    cases.append((dup, np.array([[1.0, -1.0], [-1.0, 1.0], [1.0, -1.0]])))  # same x, two labels
    cases.append((x[:1], np.array([[1.0]])))  # a single sample of a single class
    cases.append((x[:3], np.ones((3, 1))))  # one class, no negatives
    for X, Y in cases:
        for C in (1e-3, 10.0, 1e6):
            sol = fit_multikt(k(X), Y, bank.decision_function(X), C, MultiKTConfig())
            for arr in (sol.lam, sol.alpha, sol.bias, sol.loo, sol.loo_loss):
                assert np.all(np.isfinite(arr))


def test_input_and_config_errors():
    with pytest.raises(ConfigError, match="top_k"):
        MultiKTConfig(top_k=0)
    with pytest.raises(ConfigError, match="max_iter"):
        MultiKTConfig(max_iter=0)
    with pytest.raises(ShapeError):
        fit_multikt(np.eye(3), np.ones((2, 1)), np.ones((2, 1)), 1.0)
    with pytest.raises(ShapeError, match="eligible"):
        fit_multikt(np.eye(2), np.ones((2, 1)), np.ones((2, 3)), 1.0, eligible=np.ones(2, bool))
