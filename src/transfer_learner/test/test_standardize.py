

import numpy as np
import pytest
from transfer_learner.errors import ConfigError, NonFiniteError, ShapeError
from transfer_learner.standardize import Standardizer


def test_standardises_with_fit_statistics():
    rng = np.random.default_rng(0)
    X = rng.normal(3.0, 5.0, size=(200, 4))
    s = Standardizer.fit(X)
    Z = s.transform(X)
    assert np.allclose(Z.mean(axis=0), 0.0, atol=1e-12)
    assert np.allclose(Z.std(axis=0), 1.0)
    new = rng.normal(size=(3, 4))
    assert np.allclose(s.transform(new), (new - X.mean(0)) / X.std(0))


def test_constant_feature_maps_to_zero_not_nan():
    X = np.column_stack([np.full(10, 7.0), np.arange(10.0), np.full(10, 1e12)])
    s = Standardizer.fit(X)
    Z = s.transform(X)
    assert np.all(np.isfinite(Z))
    assert np.all(Z[:, 0] == 0.0)
    assert np.all(Z[:, 2] == 0.0)
    assert s.scale[0] == 1.0
    single = Standardizer.fit(np.array([[1.0, 2.0]]))
    assert np.all(single.transform(np.array([[1.0, 2.0]])) == 0.0)


def test_errors():
    with pytest.raises(NonFiniteError):
        Standardizer.fit(np.array([[1.0, np.nan]]))
    with pytest.raises(ShapeError):
        Standardizer.fit(np.zeros((0, 3)))
    # transform trusts its input (validated where it entered) but checks its own output.
    with pytest.raises(NonFiniteError):
        Standardizer(np.zeros(2), np.full(2, 1e-300)).transform(np.array([1e300, 0.0]))


def _labelled(rng, n_classes=4, per=40, d=5):
    centres = rng.normal(size=(n_classes, d)) * 4.0
    mix = rng.normal(size=(d, d))  # correlated within-class noise
    X = np.vstack([c + rng.normal(size=(per, d)) @ mix for c in centres])
    labels = [f"c{k}" for k in range(n_classes) for _ in range(per)]
    return X * rng.uniform(0.5, 50.0, size=d), labels


def _within(Z, labels):
    y = np.asarray(labels)
    C = Z.copy()
    for c in np.unique(y):
        C[y == c] -= Z[y == c].mean(axis=0)
    return C.T @ C / Z.shape[0]


def test_within_class_whitening_shrinks_towards_the_mean_variance():
    from transfer_learner.standardize import WHITEN_SHRINKAGE

    rng = np.random.default_rng(4)
    X, labels = _labelled(rng)
    s = Standardizer.fit(X, labels=labels, metric="within_class")
    var = np.linalg.eigvalsh(_within(Standardizer.fit(X).transform(X), labels))
    shrunk = (1 - WHITEN_SHRINKAGE) * var + WHITEN_SHRINKAGE * var.mean()
    W = _within(s.transform(X), labels)
    assert np.allclose(np.sort(np.diag(W)), np.sort(var / shrunk))
    assert np.allclose(W, np.diag(np.diag(W)), atol=1e-10)  # principal within-class axes
    plain = Standardizer.fit(X)
    assert np.allclose(s.transform(X[:3]), plain.transform(X[:3]) @ s.projection)
    # the map is invariant to the descriptors' units: rescaling a feature changes nothing
    Xs = X * np.array([10.0, 1.0, 1.0, 0.1, 1.0])
    again = Standardizer.fit(Xs, labels=labels, metric="within_class")
    assert np.allclose(again.transform(Xs[:5]), s.transform(X[:5]))


def test_metric_errors_and_degenerate_input():
    X = np.column_stack([np.arange(6.0), np.full(6, 2.0)])
    labels = ["a", "a", "a", "b", "b", "b"]
    with pytest.raises(ShapeError, match="label"):
        Standardizer.fit(X, metric="within_class")
    with pytest.raises(ConfigError, match="metric"):
        Standardizer.fit(X, labels=labels, metric="lda")  # type: ignore[arg-type]
    Z = Standardizer.fit(X, labels=labels, metric="within_class").transform(X)
    assert np.all(np.isfinite(Z))
    with pytest.raises(ShapeError, match="projection"):
        Standardizer(np.zeros(2), np.ones(2), np.eye(3))
    with pytest.raises(NonFiniteError, match="projection"):
        Standardizer(np.zeros(2), np.ones(2), np.full((2, 2), np.nan))


def test_axes_without_prior_variation_keep_unit_weight():
    """A feature constant over the prior set is not amplified by the whitening."""
    rng = np.random.default_rng(5)
    X, labels = _labelled(rng, d=4)
    X = np.column_stack([X, np.full(X.shape[0], 3.0)])
    s = Standardizer.fit(X, labels=labels, metric="within_class")
    x = X[0].copy()
    moved = x.copy()
    moved[4] += 2.0
    assert np.linalg.norm(s.transform(moved) - s.transform(x)) == pytest.approx(2.0)
