"""Prior training installs only priors that beat chance, are finite and load back."""

from __future__ import annotations

import numpy as np
import pytest
from transfer_learner.errors import ConfigError, ModelFileError, UnusableModelError
from transfer_learner.learner import PriorSearch, TransferLearner
from transfer_learner.lssvm import (
    C_RANGE,
    DEFAULT_GAMMA_FACTORS,
    GAMMA_RANGE,
    LSSVMGridSearch,
    chance_accuracy,
    grid_scores,
)

from transfer_learner import codec, lssvm

NAMES = [f"f{i}" for i in range(5)]


@pytest.fixture
def world(blobs):
    """Four well-separated classes of 10 samples in 5-D (raw units: x 3 + 20)."""
    rng = np.random.default_rng(7)
    X, y = blobs(rng.normal(size=(4, 5)) * 4.0, 10, rng, prefix="p")
    return X * 3.0 + 20.0, [str(v) for v in y]


def working(world) -> TransferLearner:
    """A learner with good priors and a running task of two samples."""
    X, y = world
    learner = TransferLearner()
    learner.train_priors(X, y, names=NAMES)
    learner.reset_task()
    learner.add_sample(X[0], "t0", NAMES)
    learner.add_sample(X[15], "t1", NAMES)
    return learner


def state(learner: TransferLearner):
    arrays, meta = codec.encode(learner.snapshot())
    return {k: v.copy() for k, v in arrays.items()}, meta


def assert_same(learner: TransferLearner, before) -> None:
    arrays, meta = state(learner)
    assert meta == before[1]
    assert arrays.keys() == before[0].keys()
    for key, value in arrays.items():
        assert np.array_equal(value, before[0][key]), key


@pytest.mark.parametrize(("grids", "shown"), [
    ({"cs": [5e-324]}, "C 5e-324 is outside [1e-06, 1e+08]"),
    ({"cs": [1.0, 1e300]}, "C 1e+300 is outside"),
    ({"gammas": [1e308]}, "gamma 1e+308 is outside [1e-09, 1000]"),
    ({"gammas": [5e-324]}, "gamma 5e-324 is outside"),
])
def test_grids_outside_the_documented_ranges_are_refused(world, grids, shown) -> None:
    learner = working(world)
    before = state(learner)
    X, y = world
    for source in ({}, {"X": X, "labels": y, "names": NAMES}):
        with pytest.raises(ConfigError) as info:
            learner.train_priors(**source, **grids)
        assert shown in str(info.value)
        assert "leave" in str(info.value)  # says what to do
        assert_same(learner, before)
    scores = learner.classify(X[1], NAMES).scores
    assert np.all(np.isfinite(scores))


def test_grid_search_itself_refuses_out_of_range_grids(world) -> None:
    X, y = world
    with pytest.raises(ConfigError, match="C 5e-324 is outside"):
        LSSVMGridSearch(cs=[5e-324]).fit(X, y)
    with pytest.raises(ConfigError, match="gamma 1e"):
        LSSVMGridSearch(gammas=[1e308]).fit(X, y)


def test_range_corners_train_finite_models(world) -> None:
    X, y = world
    for gamma in GAMMA_RANGE:
        for c in C_RANGE:
            model = LSSVMGridSearch(gammas=[gamma], cs=[c]).fit(X / 10.0, y).model_
            assert np.isfinite(model.alpha).all() and np.isfinite(model.bias).all()
            assert np.isfinite(model.decision_function(X / 10.0)).all()


def test_default_gamma_grid_stays_within_the_range() -> None:
    # Samples 1e6 apart: the median heuristic alone would go below the range.
    X = np.repeat(np.array([[0.0], [1e6], [2e6]]), 2, axis=0) + np.tile([[0.0], [1.0]], (3, 1))
    search = LSSVMGridSearch().fit(X, ["a", "a", "b", "b", "c", "c"])
    gammas = search.scores_.gammas
    assert gammas.min() >= GAMMA_RANGE[0] and gammas.max() <= GAMMA_RANGE[1]
    assert gammas.size <= len(DEFAULT_GAMMA_FACTORS)


@pytest.mark.filterwarnings("ignore:invalid value encountered")
def test_numerically_broken_grid_points_are_never_selected(world) -> None:
    X, y = world
    y_idx = np.unique(y, return_inverse=True)[1]
    scores = grid_scores(X / 10.0, y_idx, 4, np.array([0.05]), np.array([5e-324, 1.0]))
    assert scores.best == (0, 1)
    assert scores.accuracy[0, 0] < 0 and scores.squared_error[0, 0] == np.inf


def test_chance_is_the_larger_of_one_over_k_and_the_largest_class() -> None:
    assert chance_accuracy(np.array([0, 1, 2, 3]), 4) == 0.25
    assert chance_accuracy(np.array([0, 0, 0, 1]), 2) == 0.75


@pytest.mark.parametrize("case", ["constant features", "labels unrelated to the samples",
                                  "kernel narrower than any distance"])
def test_priors_no_better_than_chance_are_refused_and_the_working_ones_stay(world,
                                                                           case) -> None:
    X, y = world
    learner = working(world)
    before = state(learner)
    Xb, yb, grids = X, y, {}
    if case == "constant features":
        Xb = np.ones_like(X) * 3.0
    elif case == "labels unrelated to the samples":
        yb = [f"p{i % 4}" for i in range(40)]  # each class block holds every label
    else:
        grids = {"gammas": [GAMMA_RANGE[1]]}
    with pytest.raises(UnusableModelError) as info:
        learner.train_priors(Xb, yb, names=NAMES, **grids)
    message = str(info.value)
    assert "no better than chance (0.25" in message and "for 4 classes" in message
    assert "loo accuracy 0." in message and "the previous priors are kept" in message
    assert_same(learner, before)
    assert learner.phase == "task"


def test_unbalanced_classes_compare_with_the_largest_class_share() -> None:
    learner = TransferLearner()
    Xc = np.ones((12, 5))
    labels = ["a"] * 9 + ["b"] * 3  # always answering "a" scores 0.75
    with pytest.raises(UnusableModelError, match=r"chance \(0\.75, the largest class's share\)"):
        learner.train_priors(Xc, labels)
    assert learner.phase == "collecting_priors" and learner.model_version == 0


@pytest.mark.filterwarnings("ignore:invalid value encountered")
def test_non_finite_models_are_refused_even_if_a_grid_lets_them_through(world,
                                                                        monkeypatch) -> None:
    monkeypatch.setattr(lssvm, "C_RANGE", (0.0, np.inf))
    X, y = world
    learner = working(world)
    before = state(learner)
    with pytest.raises(UnusableModelError, match="non-finite model coefficients"):
        learner.train_priors(X, y, cs=[5e-324], names=NAMES)
    assert_same(learner, before)


def test_priors_that_would_not_load_back_are_refused(world, monkeypatch) -> None:
    learner = working(world)
    before = state(learner)

    def refuse(arrays, meta):
        raise ModelFileError("priors.alpha contains non-finite values")

    monkeypatch.setattr(codec, "decode", refuse)
    X, y = world
    with pytest.raises(UnusableModelError, match=r"would not load back.*non-finite"):
        learner.train_priors(X, y, names=NAMES)
    assert_same(learner, before)


def test_accepted_priors_load_back_from_a_save(world, tmp_path) -> None:
    X, y = world
    learner = TransferLearner()
    learner.train_priors(X, y, gammas=[GAMMA_RANGE[0], 0.01], cs=[C_RANGE[1]], names=NAMES)
    learner.save(tmp_path / "m")
    back = TransferLearner()
    back.load(tmp_path / "m")
    assert back.prior_result == learner.prior_result
    back.reset_task()
    back.add_sample(X[0], "t0", NAMES)
    assert np.isfinite(back.classify(X[1], NAMES).scores).all()


def test_noise_priors_can_be_prepared_for_experiments_but_stay_finite(world) -> None:
    X, _ = world
    shuffled = [f"p{i % 4}" for i in range(40)]
    learner = TransferLearner()
    prepared = learner.prepare_priors(X, shuffled, names=NAMES, require_skill=False)
    assert prepared.result.selection_accuracy <= 0.27
    assert learner.phase == "collecting_priors"
    with pytest.raises(ConfigError, match="outside"):
        PriorSearch(cs=[5e-324])  # a grid the search refuses never reaches prepare_priors
