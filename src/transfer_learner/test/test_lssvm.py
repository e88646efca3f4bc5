

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from transfer_learner.errors import ClassCountError, ConfigError, NonFiniteError, ShapeError
from transfer_learner.kernels import Kernel
from transfer_learner.lssvm import (
    EigenSystem,
    LSSVMClassifier,
    LSSVMGridSearch,
    grid_scores,
    loo_outputs,
    one_vs_all_targets,
    stratified_folds,
)


def direct_solve(omega, Y, C):
    """Solve the bordered LS-SVM system with a generic dense solver."""
    n = omega.shape[0]
    H = np.zeros((n + 1, n + 1))
    H[:n, :n] = omega + np.eye(n) / C
    H[:n, n] = 1.0
    H[n, :n] = 1.0
    sol = np.linalg.solve(H, np.vstack([Y, np.zeros((1, Y.shape[1]))]))
    return sol[:n], sol[n], H


def brute_force_loo(X, Y, gamma, C):
    k = Kernel("rbf", gamma)
    out = np.zeros_like(Y)
    for i in range(X.shape[0]):
        keep = np.arange(X.shape[0]) != i
        alpha, b, _ = direct_solve(k(X[keep]), Y[keep], C)
        out[i] = k(X[i : i + 1], X[keep]) @ alpha + b
    return out


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    n=st.integers(3, 14),
    d=st.integers(1, 4),
    n_classes=st.integers(2, 4),
    gamma=st.floats(0.05, 2.0),
    C=st.floats(0.1, 100.0),
)
def test_closed_form_loo_equals_brute_force(seed, n, d, n_classes, gamma, C):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, d))
    y_idx = rng.integers(0, n_classes, size=n)
    Y = one_vs_all_targets(y_idx, n_classes)
    system = EigenSystem(Kernel("rbf", gamma)(X))
    alpha, _, h = system.solve(C, Y)
    loo = loo_outputs(Y, alpha, h)
    assert np.max(np.abs(loo - brute_force_loo(X, Y, gamma, C))) < 1e-8


def test_eigen_solution_equals_direct_solution_and_diag_of_inverse():
    rng = np.random.default_rng(3)
    X = rng.normal(size=(25, 3))
    Y = one_vs_all_targets(rng.integers(0, 3, 25), 3)
    omega = Kernel("rbf", 0.4)(X)
    system = EigenSystem(omega)
    for C in (0.01, 1.0, 1e4):
        alpha, b, h = system.solve(C, Y)
        alpha_d, b_d, H = direct_solve(omega, Y, C)
        assert np.allclose(alpha, alpha_d, atol=1e-8 * max(1.0, np.abs(alpha_d).max()))
        assert np.allclose(b, b_d, atol=1e-8)
        assert np.allclose(h, np.diag(np.linalg.inv(H))[:25], rtol=1e-6)
        assert np.allclose(alpha.sum(axis=0), 0.0, atol=1e-8)


def test_classifier_fits_separable_classes_and_reports_loo():
    rng = np.random.default_rng(4)
    centres = np.array([[0.0, 0.0], [6.0, 0.0], [0.0, 6.0]])
    X = np.vstack([c + rng.normal(size=(15, 2)) for c in centres])
    y = np.repeat(["a", "b", "c"], 15)
    clf = LSSVMClassifier(gamma=0.2, C=10.0).fit(X, y)
    assert list(clf.predict(centres)) == ["a", "b", "c"]
    assert clf.loo_accuracy_ > 0.95
    assert clf.decision_function(X).shape == (45, 3)
    assert clf.model_.classes == ("a", "b", "c")


def test_grid_search_picks_the_best_cell_and_kfold_works():
    rng = np.random.default_rng(5)
    centres = rng.normal(size=(4, 5)) * 2.0
    X = np.vstack([c + rng.normal(size=(20, 5)) for c in centres])
    y = np.repeat(list("abcd"), 20)
    gs = LSSVMGridSearch(gammas=[1e-4, 0.05, 0.2, 50.0], cs=[1e-3, 1.0, 100.0]).fit(X, y)
    acc = gs.scores_.accuracy
    assert gs.score_ == acc.max()
    assert gs.gamma_ not in (1e-4, 50.0)  # degenerate kernels lose under LOO
    # The LOO score of the chosen cell is the refit classifier's own LOO accuracy.
    assert gs.loo_accuracy_ == pytest.approx(gs.score_)
    kf = LSSVMGridSearch(gammas=[0.05, 0.2], cs=[1.0, 100.0], selection="kfold").fit(X, y)
    assert 0.8 < kf.score_ <= 1.0
    default = LSSVMGridSearch().fit(X, y)
    assert default.scores_.accuracy.shape == (8, 6)


def test_kfold_scores_equal_explicit_fold_refits():
    rng = np.random.default_rng(6)
    X = rng.normal(size=(30, 3))
    y_idx = rng.integers(0, 3, 30)
    scores = grid_scores(X, y_idx, 3, np.array([0.3]), np.array([5.0]), "kfold", 5, seed=1)
    folds = stratified_folds(y_idx, 5, 1)
    correct = 0
    for f in range(5):
        te = folds == f
        clf = LSSVMClassifier(0.3, 5.0).fit(X[~te], y_idx[~te])
        correct += np.sum(clf.classes_[np.argmax(clf.decision_function(X[te]), 1)] == y_idx[te])
    assert scores.accuracy[0, 0] == pytest.approx(correct / 30)


def test_stratified_folds_spread_each_class():
    y = np.repeat([0, 1, 2], [10, 7, 3])
    folds = stratified_folds(y, 5, 0)
    for c in range(3):
        counts = np.bincount(folds[y == c], minlength=5)
        assert counts.max() - counts.min() <= 1


def test_input_errors():
    X = np.zeros((4, 2))
    with pytest.raises(ClassCountError, match="two classes"):
        LSSVMClassifier().fit(X, ["a"] * 4)
    with pytest.raises(ShapeError):
        LSSVMClassifier().fit(X, ["a", "b"])
    with pytest.raises(NonFiniteError):
        LSSVMClassifier().fit(np.array([[np.inf, 0.0], [0.0, 0.0]]), ["a", "b"])
    with pytest.raises(ConfigError, match="C"):
        LSSVMClassifier(C=-1.0).fit(np.eye(2), ["a", "b"])
    with pytest.raises(ConfigError, match="gammas"):
        LSSVMGridSearch(gammas=[]).fit(np.eye(2), ["a", "b"])
    with pytest.raises(ConfigError, match="selection"):
        LSSVMGridSearch(selection="holdout").fit(np.eye(2), ["a", "b"])  # type: ignore[arg-type]
    with pytest.raises(ClassCountError, match="too few"):
        LSSVMGridSearch(selection="kfold").fit(np.eye(3), ["a", "b", "a"])


def test_degenerate_inputs_stay_finite():
    # Duplicates (even with different labels), constant features, one sample per class.
    X = np.array([[1.0, 5.0], [1.0, 5.0], [1.0, 5.0], [2.0, 5.0]])
    y = ["a", "b", "a", "c"]
    for C in (1e-3, 1.0, 1e6):
        clf = LSSVMClassifier(gamma=1.0, C=C).fit(X, y)
        assert np.all(np.isfinite(clf.loo_decision_))
        assert np.all(np.isfinite(clf.decision_function(X)))
    gs = LSSVMGridSearch().fit(X, y)
    assert np.isfinite(gs.score_)
    one = LSSVMClassifier().fit(np.array([[0.0], [1.0]]), ["a", "b"])
    assert np.all(np.isfinite(one.loo_decision_))
