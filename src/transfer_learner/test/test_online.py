

import copy
import warnings
from dataclasses import replace

import numpy as np
import pytest
from sklearn.linear_model import SGDClassifier
from transfer_learner.codec import decode_hybrid, decode_pa, task_arrays
from transfer_learner.errors import ConfigError, LabelError, NonFiniteError, ShapeError
from transfer_learner.kernels import Kernel
from transfer_learner.multikt import MultiKTConfig
from transfer_learner.online import HybridConfig, HybridLearner, KernelPA

# -- acceptance 3: the no-transfer PA equals scikit-learn's PA-I ------------------------


def _stream(rng, n, d, n_classes, first_all=True):
    centres = rng.normal(size=(n_classes, d)) * 2.0
    labels = list(rng.permutation(n_classes)) if first_all else []
    labels += list(rng.integers(0, n_classes, n - len(labels)))
    X = np.array([centres[c] + rng.normal(size=d) for c in labels])
    return X, np.array([f"k{c}" for c in labels])


@pytest.mark.parametrize(("first_all", "seed"), [(True, 0), (False, 1), (False, 2)])
def test_linear_kernel_pa_matches_sklearn_sgd_pa1_sample_by_sample(first_all, seed):
    """scikit-learn's pa1 without intercept is PA-I: θ = min(η, hinge/‖x‖²), w += θ y x.

    With fit_intercept=True it would also add θ y to an intercept while using ‖x‖² (not
    ‖x‖² + 1) as the norm, which is no kernel PA; so the reference runs without it.
    """
    rng = np.random.default_rng(seed)
    X, y = _stream(rng, 60, 5, 4, first_all)
    probe = rng.normal(size=(30, 5)) * 2.0
    classes = np.array(sorted(set(y)))
    sk = SGDClassifier(loss="hinge", penalty=None, learning_rate="pa1", eta0=1.0,
                       fit_intercept=False, random_state=0)
    ours = KernelPA(Kernel("linear"), 5)
    for t in range(len(y)):
        seen = list(ours.classes)
        if seen:
            cols = [int(np.searchsorted(classes, c)) for c in seen]
            sk_scores = sk.decision_function(X[t : t + 1])[0, cols]
            before = ours.learn_one(X[t], str(y[t]), return_prediction=True)
            assert before == seen[int(np.argmax(sk_scores))]
        else:
            ours.learn_one(X[t], str(y[t]))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sk.partial_fit(X[t : t + 1], y[t : t + 1], classes=classes)
        cols = [int(np.searchsorted(classes, c)) for c in ours.classes]
        assert np.allclose(ours.decision_function(probe), sk.decision_function(probe)[:, cols],
                           atol=1e-9)
    if first_all:  # every class known: full predictions agree, including argmax ties order
        order = [ours.classes.index(c) for c in classes]
        assert np.allclose(ours.decision_function(probe)[:, order], sk.decision_function(probe))
        assert list(sk.predict(probe)) == ours.predict(probe)


def test_rbf_pa_equals_its_dual_definition():
    rng = np.random.default_rng(3)
    X, y = _stream(rng, 40, 3, 3)
    k = Kernel("rbf", 0.3)
    pa = KernelPA(k, 3)
    pa.partial_fit(X, list(y))
    # Direct recomputation: f_c(x_t) from all earlier updates, θ from the PA-I rule.
    classes = list(dict.fromkeys(y))
    coef = np.zeros((40, 3))
    for t in range(40):
        f = np.array([sum(coef[i, c] * k(X[i : i + 1], X[t : t + 1])[0, 0] for i in range(t))
                      for c in range(3)])
        ys = np.where(np.array(classes) == y[t], 1.0, -1.0)
        coef[t] = ys * np.minimum(1.0, np.maximum(0.0, 1.0 - ys * f) / 1.0)
    probe = rng.normal(size=(10, 3))
    assert np.allclose(pa.decision_function(probe), k(probe, X) @ coef, atol=1e-10)


def test_crammer_step_updates_true_and_best_wrong_class():
    step = KernelPA(Kernel("linear"), 2)._pa_coefficients
    # True class 1, best wrong class 0: gap loss 1 - (-0.2 - 0.3) = 1.5, θ = 1.5/(2·2).
    assert step(np.array([0.3, -0.2, 0.1]), 1, 2.0, "crammer").tolist() == [-0.375, 0.375, 0.0]
    # θ is capped at η = 1; a margin of at least 1 means no step.
    assert step(np.array([5.0, -5.0]), 1, 0.1, "crammer").tolist() == [-1.0, 1.0]
    assert not step(np.array([-1.0, 0.5]), 1, 1.0, "crammer").any()
    assert not step(np.array([0.4]), 0, 1.0, "crammer").any()  # one class: nothing to beat


def test_open_ended_classes_and_learning(prior_world, blobs):
    bank = prior_world["bank"]
    rng = np.random.default_rng(8)
    centres = prior_world["new_centres"]
    Xt, yt = blobs(centres, 30, rng, prefix="n")
    for learner in (HybridLearner(bank), KernelPA(bank.groups[0].kernel, 6)):
        for _t in range(6):
            for c in rng.permutation(6):
                learner.learn_one(centres[c] + rng.normal(size=6), f"n{c}")
        assert set(learner.classes) == {f"n{c}" for c in range(6)}
        assert learner.samples_per_class == (6,) * 6
        assert np.mean(np.array(learner.predict(Xt)) == yt) > 0.8
    late = HybridLearner(bank)
    for c in (0, 1, 0):
        late.learn_one(centres[c] + rng.normal(size=6), f"n{c}")
    late.learn_one(centres[2], "n2")  # a new label opens a class
    assert late.classes == ("n0", "n1", "n2")
    assert late.predict(centres[2][None, :]) == ["n2"]


def test_replay_gives_new_classes_the_updates_they_missed():
    rng = np.random.default_rng(9)
    X, y = _stream(rng, 30, 3, 3, first_all=False)
    k = Kernel("rbf", 0.5)
    late = KernelPA(k, 3)
    late.partial_fit(X, list(y))
    # A PA that knew all classes from the start: seed each class with a no-op (far) sample.
    known = KernelPA(k, 3)
    for c in sorted(set(y)):  # classes known from the start: nothing to replay
        known._open_class(c)
    known.partial_fit(X, list(y))
    order = [known.classes.index(c) for c in late.classes]
    probe = rng.normal(size=(8, 3))
    assert np.allclose(late.decision_function(probe), known.decision_function(probe)[:, order])


def test_state_round_trip_continues_identically(prior_world, blobs):
    rng = np.random.default_rng(10)
    X, y = blobs(prior_world["new_centres"], 3, rng, prefix="n")
    order = rng.permutation(len(y))
    for make in (lambda: HybridLearner(prior_world["bank"]),
                 lambda: KernelPA(prior_world["bank"].groups[0].kernel, 6)):
        a = make()
        for i in order[:10]:
            a.learn_one(X[i], str(y[i]))
        state = copy.deepcopy(task_arrays(a))
        b = (decode_hybrid(state, prior_world["bank"]) if isinstance(a, HybridLearner)
             else decode_pa(state))
        for i in order[10:]:
            a.learn_one(X[i], str(y[i]))
            b.learn_one(X[i], str(y[i]))
        probe = rng.normal(size=(5, 6))
        assert np.array_equal(a.decision_function(probe), b.decision_function(probe))


def test_degenerate_streams_stay_finite(prior_world):
    bank = prior_world["bank"]
    x = prior_world["new_centres"][0]
    probe = np.vstack([x, x + 100.0, np.zeros(6)])
    streams = [
        [(x, "a")],  # one sample, one class
        [(x, "a"), (x, "a"), (x, "a")],  # duplicates of one class
        [(x, "a"), (x, "b"), (x, "a"), (x, "b")],  # identical samples, two labels
        [(np.zeros(6), "a"), (np.zeros(6), "b"), (np.zeros(6), "c")],  # constant features
    ]
    configs = [
        HybridConfig(), HybridConfig(multikt=replace(HybridConfig().multikt, optimize_lambda=False))
    ]
    for stream in streams:
        for make in [lambda c=c: HybridLearner(bank, c) for c in configs] + [
            lambda: KernelPA(bank.groups[0].kernel, 6),
            lambda: KernelPA(Kernel("linear"), 6),
        ]:
            learner = make()
            for xi, lab in stream:
                learner.learn_one(xi, lab, return_prediction=True)
            assert np.all(np.isfinite(learner.decision_function(probe)))


def test_batch_input_errors(prior_world):
    """partial_fit is a batch entry point: it validates the whole batch before learning."""
    learner = HybridLearner(prior_world["bank"])
    good = np.zeros((2, 6))
    with pytest.raises(ShapeError):
        learner.partial_fit(np.zeros((2, 5)), ["a", "b"])
    with pytest.raises(NonFiniteError):
        learner.partial_fit(np.vstack([good[:1], np.full((1, 6), np.nan)]), ["a", "b"])
    with pytest.raises(LabelError):
        learner.partial_fit(good, ["a", ""])
    with pytest.raises(ShapeError):
        learner.partial_fit(good, ["a"])
    assert learner.n_samples == 0
    with pytest.raises(ConfigError, match="class_balance must be False"):
        HybridConfig(multikt=MultiKTConfig())
    with pytest.raises(ConfigError, match="C"):
        HybridConfig(C=0.0)


def test_prediction_before_an_update_is_the_full_prediction(prior_world, blobs):
    """learn_one's prediction (read from the step's own scores where it can) is what
    decision_function answers just before the update, in every branch of the step."""
    bank = prior_world["bank"]
    rng = np.random.default_rng(14)
    centres = prior_world["new_centres"]
    stream = [(centres[c] + rng.normal(size=6), f"n{c}")
              for c in [0, 1, 0, 2, 1, 3, 0, 4, 2, 5, 3, 1, 4, 0, 5, 2]]
    for make in (lambda: HybridLearner(bank), lambda: KernelPA(bank.groups[0].kernel, 6)):
        learner = make()
        for x, lab in stream:
            expected = (learner.predict(x[None, :])[0] if learner.classes else None)
            assert learner.learn_one(x, lab, return_prediction=True) == expected
