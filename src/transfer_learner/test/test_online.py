# ruff: noqa: RUF002, RUF003 -- maths notation of docs/method.md (X, Y, C, Greek)

import copy
import warnings
from dataclasses import replace

import numpy as np
import pytest
from sklearn.linear_model import SGDClassifier
from transfer_learner.codec import decode_hybrid, decode_pa, task_arrays
from transfer_learner.errors import ConfigError, LabelError, NonFiniteError, ShapeError
from transfer_learner.kernels import Kernel
from transfer_learner.multikt import MultiKTClassifier, MultiKTConfig, fit_multikt
from transfer_learner.online import TUNED_HYBRID, HybridConfig, HybridLearner, KernelPA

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


# -- acceptance 4: the hybrid's scores equal a recomputation from its definition ---------


def naive_hybrid(bank, cfg, stream, X_eval):
    """The hybrid written out term by term from the definition (slow on purpose)."""
    k = bank.groups[0].kernel
    C = cfg.C or bank.groups[0].C
    K = bank.n_priors
    s = cfg.sigma_scale if cfg.sigma_scale is not None else 1.0 / np.sqrt(K)

    def g(x):
        return bank.decision_function(x[None, :])[0]

    classes, xs, labs = [], [], []
    init = {}
    pa_terms = []  # (x_t, σ_t, {class: θ y})

    def phi(c, x):
        start = init[c]
        out = start["L"] @ g(x) + start["b"]
        for i, a in enumerate(start["alpha"]):
            out += a * k(xs[i][None, :], x[None, :])[0, 0]
        return out

    def f(c, x):
        sx = np.clip(g(x), -1, 1)
        out = phi(c, x) + init[c]["v"] @ sx
        for xt, st, coef in pa_terms:
            if c in coef:
                out += coef[c] * (k(xt[None, :], x[None, :])[0, 0] + s * s * st @ sx)
        return out

    def multikt(cls):
        X = np.array(xs)
        Y = np.array([[1.0 if lab == c else -1.0 for c in cls] for lab in labs])
        sol = fit_multikt(k(X), Y, bank.decision_function(X), C, cfg.multikt)
        lam = sol.lambda_dense(K)
        for j, c in enumerate(cls):
            init[c] = {
                "L": lam[j],
                "alpha": sol.alpha[:, j],
                "b": sol.bias[j],
                "v": {"ones": np.ones(K), "lambda": lam[j], "zeros": np.zeros(K)}[cfg.sigma_init],
            }

    init_phase = True
    for x, lab in stream:
        new = lab not in classes
        if init_phase and new:
            classes.append(lab)
            xs.append(x)
            labs.append(lab)
            continue
        if init_phase:
            multikt(list(classes))
            init_phase = False
        skip = None
        xs.append(x)
        labs.append(lab)
        if new:
            classes.append(lab)
            multikt([lab])
            skip = lab
        sx = np.clip(g(x), -1, 1)
        norm2 = 1.0 + s * s * sx @ sx
        m = {c: f(c, x) - (0.0 if cfg.init_in_margin else phi(c, x)) for c in classes}
        coef = {}
        if cfg.multiclass == "ova":
            for c in classes:
                if c == skip:
                    continue
                yc = 1.0 if c == lab else -1.0
                coef[c] = yc * min(cfg.eta, max(0.0, 1.0 - yc * m[c]) / norm2)
        else:
            r = max((c for c in classes if c != lab), key=lambda c: m[c])
            theta = min(cfg.eta, max(0.0, 1.0 - (m[lab] - m[r])) / (2.0 * norm2))
            coef = {lab: theta, r: -theta}
        pa_terms.append((x, sx, coef))
    return classes, np.array([[f(c, x) for c in classes] for x in X_eval])


HYBRID_CONFIGS = [
    HybridConfig(),
    HybridConfig(sigma_init="lambda", sigma_scale=None),
    HybridConfig(sigma_init="zeros", init_in_margin=False, eta=0.5, sigma_scale=0.3),
    HybridConfig(multiclass="crammer", sigma_init="lambda"),
]


@pytest.mark.parametrize(
    "cfg", HYBRID_CONFIGS, ids=["paper", "lambda", "margin-pa", "crammer"]
)
def test_hybrid_scores_equal_recomputation_from_definition(prior_world, blobs, cfg):
    rng = np.random.default_rng(11)
    centres = prior_world["new_centres"]
    stream = []
    for c in rng.permutation(4):  # the first sample of four classes: Multi-KT
        stream.append((centres[c] + rng.normal(size=6), f"n{c}"))
    for t in range(16):  # then PA steps, and class n4 opens mid-stream
        c = int(rng.integers(0, 5 if t >= 5 else 4))
        stream.append((centres[c] + rng.normal(size=6), f"n{c}"))
    assert any(lab == "n4" for _, lab in stream[9:])
    assert all(lab != "n4" for _, lab in stream[:9])
    X_eval = rng.normal(size=(6, 6)) * 2.0
    learner = HybridLearner(prior_world["bank"], cfg)
    for x, lab in stream:
        learner.learn_one(x, lab)
    assert learner.active_priors == prior_world["bank"].names
    classes, expected = naive_hybrid(prior_world["bank"], cfg, stream, X_eval)
    assert list(learner.classes) == classes
    assert np.max(np.abs(learner.decision_function(X_eval) - expected)) < 1e-9


def test_initial_hybrid_equals_multikt(prior_world, blobs):
    bank = prior_world["bank"]
    rng = np.random.default_rng(5)
    X1, y1 = blobs(prior_world["new_centres"], 1, rng, prefix="n")
    probe = rng.normal(size=(20, 6)) * 2.0
    exact = HybridLearner(bank, HybridConfig(sigma_init="zeros"))
    exact.partial_fit(X1, list(y1))
    mkt = MultiKTClassifier(bank).fit(X1, y1)
    assert np.allclose(exact.decision_function(probe), mkt.decision_function(probe), atol=1e-10)
    _, lam = exact.lambdas()
    assert np.allclose(lam, mkt.lambda_)


def test_refit_variant_is_multikt_on_all_samples_so_far(prior_world, blobs):
    bank = prior_world["bank"]
    rng = np.random.default_rng(6)
    X, y = blobs(prior_world["new_centres"], 3, rng, prefix="n")
    order = rng.permutation(len(y))
    learner = HybridLearner(bank, HybridConfig(refit_each_sample=True, sigma_init="zeros"))
    probe = rng.normal(size=(10, 6)) * 2.0
    for t, i in enumerate(order):
        learner.learn_one(X[i], str(y[i]))
        seen = order[: t + 1]
        if len(set(y[seen])) >= 2 and t % 4 == 0:
            mkt = MultiKTClassifier(bank).fit(X[seen], y[seen])
            cols = [list(mkt.classes_).index(c) for c in learner.classes]
            assert np.allclose(learner.decision_function(probe),
                               mkt.decision_function(probe)[:, cols], atol=1e-9)


def test_refit_beyond_the_cap_follows_a_geometric_schedule(prior_world, blobs, monkeypatch):
    import transfer_learner.hybrid as online

    cfg = HybridConfig(refit_each_sample=True, refit_max_samples=8, refit_growth=0.5,
                       sigma_init="zeros")
    assert [n for n in range(1, 31) if cfg.refit_due(n)] == [*range(1, 9), 12, 18, 27]
    assert all(HybridConfig(refit_each_sample=True, refit_max_samples=None).refit_due(n)
               for n in range(1, 500))
    bank = prior_world["bank"]
    rng = np.random.default_rng(12)
    centres = prior_world["new_centres"]
    X, y = blobs(centres, 5, rng, prefix="n")
    by_class = [np.flatnonzero(y == c) for c in sorted(set(y))]
    order = np.concatenate([rng.permutation([ix[t] for ix in by_class]) for t in range(5)])
    calls = []
    real_fit = online.fit_multikt
    monkeypatch.setattr(online, "fit_multikt", lambda *a, **k: calls.append(1) or real_fit(*a, **k))
    learner = HybridLearner(bank, cfg)
    probe = rng.normal(size=(10, 6)) * 2.0
    differs = 0
    for t, i in enumerate(order):
        learner.learn_one(X[i], str(y[i]))
        seen = order[: t + 1]
        scores = learner.decision_function(probe)
        if len(set(y[seen])) >= 2:
            mkt = MultiKTClassifier(bank, config=cfg.multikt).fit(X[seen], y[seen])
            cols = [list(mkt.classes_).index(c) for c in learner.classes]
            same = np.allclose(scores, mkt.decision_function(probe)[:, cols], atol=1e-9)
            assert same or not cfg.refit_due(t + 1), f"no refit at n = {t + 1}"
            differs += not same
        if t == 13:
            saved = copy.deepcopy(task_arrays(learner))
    assert len(calls) == 8 + 3 and differs >= 10  # samples between refits wait
    Xt, yt = blobs(centres, 20, rng, prefix="n")
    every = HybridLearner(bank, replace(cfg, refit_max_samples=None)).partial_fit(
        X[order], [str(v) for v in y[order]])
    acc = [np.mean(np.array(m.predict(Xt)) == yt) for m in (learner, every)]
    assert acc[0] >= acc[1] - 0.05
    resumed = decode_hybrid(saved, bank)
    for i in order[14:]:
        resumed.learn_one(X[i], str(y[i]))
    assert np.array_equal(resumed.decision_function(probe), learner.decision_function(probe))
    with pytest.raises(ConfigError, match="refit_max_samples"):
        HybridConfig(refit_max_samples=0)
    with pytest.raises(ConfigError, match="refit_growth"):
        HybridConfig(refit_growth=1e308)


def test_sigma_weights_start_equal_for_every_class_under_preselection(prior_world, blobs):
    """With many priors each class pre-selects its own candidates; the σ term must not
    shift one class's score against another's (it did: ones on own candidates only)."""
    from transfer_learner.lssvm import LSSVMModel
    from transfer_learner.priors import PriorBank

    real = prior_world["bank"].groups[0]
    rng = np.random.default_rng(13)
    n_noise = 500
    noise = LSSVMModel(
        real.kernel, real.C, real.support, rng.normal(size=(real.support.shape[0], n_noise)),
        rng.normal(size=n_noise) * 0.5, tuple(f"noise{i}" for i in range(n_noise)),
    )
    big = PriorBank([noise, real])
    Xn, yn = blobs(prior_world["centres"][[1, 3, 5, 11]], 1, rng, prefix="n")
    probe = rng.normal(size=(20, 6)) * 2.0
    scores = {}
    for init in ("ones", "zeros"):
        cfg = HybridConfig(sigma_init=init, multikt=MultiKTConfig(top_k=5, min_prior_auc=None,
                                                                  min_prior_z=None))
        h = HybridLearner(big, cfg).partial_fit(Xn, [str(v) for v in yn])
        scores[init] = h.decision_function(probe)
        assert len(h.active_priors) > 5  # the classes did pick different candidates
    sigma_term = scores["ones"] - scores["zeros"]
    assert np.allclose(sigma_term, sigma_term[:, :1], atol=1e-12)
    assert np.abs(sigma_term).max() > 0.1  # the term is there, just class-independent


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
    late = HybridLearner(bank, HybridConfig(sigma_init="zeros"))
    for c in (0, 1, 0):
        late.learn_one(centres[c] + rng.normal(size=6), f"n{c}")
    assert not late.in_init_phase
    late.learn_one(centres[2], "n2")  # a new label opens a class from Multi-KT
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
    for make in (lambda: HybridLearner(prior_world["bank"], HybridConfig(sigma_scale=None)),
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
        HybridConfig(), HybridConfig(multiclass="crammer"), HybridConfig(refit_each_sample=True)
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
    with pytest.raises(ConfigError, match="sigma_init"):
        HybridConfig(sigma_init="random")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="eta"):
        HybridConfig(eta=0.0)


def test_prediction_before_an_update_is_the_full_prediction(prior_world, blobs):
    """learn_one's prediction (read from the step's own scores where it can) is what
    decision_function answers just before the update, in every branch of the step."""
    bank = prior_world["bank"]
    rng = np.random.default_rng(14)
    centres = prior_world["new_centres"]
    stream = [(centres[c] + rng.normal(size=6), f"n{c}")
              for c in [0, 1, 0, 2, 1, 3, 0, 4, 2, 5, 3, 1, 4, 0, 5, 2]]
    for make in (lambda: HybridLearner(bank), lambda: HybridLearner(bank, TUNED_HYBRID),
                 lambda: HybridLearner(bank, HybridConfig(init_in_margin=False)),
                 lambda: KernelPA(bank.groups[0].kernel, 6)):
        learner = make()
        for x, lab in stream:
            expected = (learner.predict(x[None, :])[0] if learner.classes else None)
            assert learner.learn_one(x, lab, return_prediction=True) == expected
