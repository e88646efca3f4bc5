"""The shipped task learner equals a from-scratch Multi-KT solve after every sample."""



import numpy as np
import pytest
import transfer_learner.hybrid as hybrid
from transfer_learner.hybrid import HybridConfig, HybridLearner
from transfer_learner.multikt import MultiKTConfig, SharedSystem, fit_multikt

RTOL = 1e-8


def _stream(prior_world, n, seed):
    """n samples: three classes from the start, a fourth from sample 100, a fifth from 250
    (late classes), each later sample of an already-seen class."""
    rng = np.random.default_rng(seed)
    centres = prior_world["new_centres"]
    out = []
    for t in range(n):
        n_open = 3 + (t >= 100) + (t >= 250)
        c = int(rng.integers(0, n_open)) if t >= 3 else t
        if t in (100, 250):
            c = n_open - 1
        out.append((centres[c] + rng.normal(size=6), f"n{c}"))
    return out


def _batch(learner, probe):
    """Multi-KT from scratch on the learner's samples: (alpha, bias, dense λ, probe scores)."""
    n = learner.n_samples
    X = learner.samples
    y = np.asarray([learner.classes.index(lab) for lab in learner.sample_labels])
    Y = -np.ones((n, learner.n_classes))
    Y[np.arange(n), y] = 1.0
    bank = learner.priors
    mk = learner.config.multikt
    sol = fit_multikt(learner.kernel(X), Y, bank.decision_function(X), learner.C, mk,
                      bank.eligible(mk.min_prior_auc, mk.min_prior_z))
    lam = sol.lambda_dense(bank.n_priors)
    scores = (learner.kernel(probe, X) @ sol.alpha + sol.bias
              + bank.decision_function(probe) @ lam.T)
    return sol.alpha, sol.bias, lam, scores


def _check_equal(learner, probe):
    alpha, bias, lam, scores = _batch(learner, probe)
    n, M = learner.n_samples, learner.n_classes
    answer = learner.decision_function(probe)  # reading the model brings it up to date
    got = (learner._A[:n, :M], learner._b[:M], learner._lam[:M], answer)
    for name, a, b in zip(("alpha", "bias", "lambda", "scores"), got,
                          (alpha, bias, lam, scores), strict=True):
        err = float(np.max(np.abs(a - b))) / max(1.0, float(np.max(np.abs(b))))
        assert err <= RTOL, f"{name} differs by {err:.2e} (relative) at n = {n}"


@pytest.mark.parametrize(("config", "n"), [
    (HybridConfig(), 300),
    (HybridConfig(C=30.0, multikt=MultiKTConfig(radius=1.0, class_balance=False, top_k=3,
                                                min_prior_auc=None, min_prior_z=None)), 120),
], ids=["default", "top3-noguard-radius1"])
def test_every_add_sample_equals_the_batch_solve(prior_world, config, n):
    """Checked after every one of the first 30 samples, around each late class and every
    10th sample to n: the factor and products carry every earlier update, so an inexact
    update would show at every later check."""
    learner = HybridLearner(prior_world["bank"], config)
    probe = np.random.default_rng(1).normal(size=(7, 6)) * 2.5
    checked = {*range(1, 31), *range(10, n + 1, 10), 100, 101, 102, 250, 251, 252, n}
    for x, lab in _stream(prior_world, n, seed=3):
        learner.learn_one(x, lab)
        if learner.n_samples in checked:
            _check_equal(learner, probe)
    assert learner.n_classes == (5 if n > 250 else 4)
    assert learner.refactors == 0
    assert np.any(learner.lambdas()[1] != 0.0)  # the priors do take part


def test_refactor_rebuilds_the_same_system(prior_world):
    learner = HybridLearner(prior_world["bank"])
    stream = _stream(prior_world, 160, seed=4)
    for x, lab in stream[:150]:
        learner.learn_one(x, lab)
    before = learner.system(), learner.factor()
    learner.refactor()
    after = learner.system(), learner.factor()
    for a, b in zip((*before[0].__dict__.values(), before[1]),
                    (*after[0].__dict__.values(), after[1]), strict=True):
        assert np.allclose(a, b, rtol=1e-10, atol=1e-10)
    probe = np.random.default_rng(2).normal(size=(5, 6)) * 2.5
    for x, lab in stream[150:]:
        learner.learn_one(x, lab)
    _check_equal(learner, probe)


def test_a_tripped_guard_refactors_and_stays_exact(prior_world, monkeypatch):
    """δ² ≥ 1/C always holds; with the bound forced past it every sample re-factors."""
    monkeypatch.setattr(hybrid, "SCHUR_TOL", -1e300)
    learner = HybridLearner(prior_world["bank"])
    probe = np.random.default_rng(5).normal(size=(5, 6)) * 2.5
    for x, lab in _stream(prior_world, 40, seed=5):
        learner.learn_one(x, lab)
    assert learner.refactors == 40
    _check_equal(learner, probe)


def test_a_long_task_keeps_its_system_equal_to_a_fresh_inverse(prior_world):
    """After 1000 updates the products the learner carries (M⁻¹ applied to the ones, the
    prior outputs and the labels, and diag(M⁻¹)) and its model equal those of a fresh
    inverse of Ω + I/C: the rank-one updates accumulate no error past round-off."""
    learner = HybridLearner(prior_world["bank"])
    for x, lab in _stream(prior_world, 1000, seed=6):
        learner.learn_one(x, lab)
    n, X, bank = learner.n_samples, learner.samples, learner.priors
    Y = -np.ones((n, learner.n_classes))
    Y[np.arange(n), [learner.classes.index(lab) for lab in learner.sample_labels]] = 1.0
    inverse = np.linalg.inv(learner.kernel(X) + np.eye(n) / learner.C)
    fresh, mine = SharedSystem.from_inverse(inverse, Y, bank.decision_function(X)), learner.system()
    for name in ("v", "MinvY", "MinvP", "diag"):
        a, b = getattr(mine, name), getattr(fresh, name)
        err = float(np.max(np.abs(a - b))) / float(np.max(np.abs(b)))
        assert err <= RTOL, f"{name} differs by {err:.2e} (relative) at n = {n}"
    _check_equal(learner, np.random.default_rng(7).normal(size=(5, 6)) * 2.5)
    assert learner.refactors == 0
