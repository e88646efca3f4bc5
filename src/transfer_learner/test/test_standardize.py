

import numpy as np
import pytest
from transfer_learner.errors import NonFiniteError, ShapeError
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
    s = Standardizer.identity(3)
    with pytest.raises(ShapeError, match="expected 3"):
        s.transform(np.zeros(4))
    with pytest.raises(NonFiniteError):
        Standardizer(np.zeros(2), np.full(2, 1e-300)).transform(np.array([1e300, 0.0]))
