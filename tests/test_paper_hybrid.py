"""The experiments' paper hybrid (Multi-KT once, then PA-I) and batch Multi-KT references."""

# ruff: noqa: RUF002, RUF003 -- maths notation of docs/method.md (X, Y, C, Greek)

import numpy as np
import pytest
from threadpoolctl import threadpool_limits
from transfer_learner.lssvm import LSSVMGridSearch, LSSVMModel
from transfer_learner.multikt import MultiKTClassifier, MultiKTConfig, fit_multikt
from transfer_learner.priors import PriorBank

from experiments.paper_hybrid import BatchMultiKT, PaperConfig, PaperHybrid


def _blobs(centres, n_per, rng, prefix="c"):
    X = np.vstack([c + rng.normal(size=(n_per, centres.shape[1])) for c in centres])
    return X, np.repeat([f"{prefix}{i}" for i in range(len(centres))], n_per)


@pytest.fixture(name="blobs")
def blobs_fixture():
    return _blobs


@pytest.fixture(scope="module")
def prior_world():
    """Ten prior textures in 6-D and six new ones, three of them equal to priors."""
    with threadpool_limits(limits=1, user_api="blas"):
        rng = np.random.default_rng(42)
        centres = rng.normal(size=(16, 6)) * 2.5
        Xp, yp = _blobs(centres[:10], 30, rng, prefix="p")
        search = LSSVMGridSearch(gammas=[0.05, 0.1, 0.2], cs=[1.0, 10.0, 100.0]).fit(Xp, yp)
    return {"centres": centres, "new_centres": np.vstack([centres[[1, 3, 5]], centres[10:13]]),
            "bank": PriorBank([search.model_])}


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

    def f(c, x):
        start = init[c]
        sx = np.clip(g(x), -1, 1)
        out = start["L"] @ g(x) + start["b"] + start["v"] @ sx
        for i, a in enumerate(start["alpha"]):
            out += a * k(xs[i][None, :], x[None, :])[0, 0]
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
        m = {c: f(c, x) for c in classes}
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


PAPER_CONFIGS = [
    PaperConfig(),
    PaperConfig(sigma_init="lambda", sigma_scale=None),
    PaperConfig(sigma_init="zeros", eta=0.5, sigma_scale=0.3),
    PaperConfig(multiclass="crammer", sigma_init="lambda"),
]


@pytest.mark.parametrize(
    "cfg", PAPER_CONFIGS, ids=["paper", "lambda", "zeros-eta", "crammer"]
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
    learner = PaperHybrid(prior_world["bank"], cfg)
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
    exact = PaperHybrid(bank, PaperConfig(sigma_init="zeros"))
    exact.partial_fit(X1, list(y1))
    mkt = MultiKTClassifier(bank).fit(X1, y1)
    assert np.allclose(exact.decision_function(probe), mkt.decision_function(probe), atol=1e-10)
    _, lam = exact.lambdas()
    assert np.allclose(lam, mkt.lambda_)


def test_batch_reference_is_multikt_on_all_samples_so_far(prior_world, blobs):
    bank = prior_world["bank"]
    rng = np.random.default_rng(6)
    X, y = blobs(prior_world["new_centres"], 3, rng, prefix="n")
    order = rng.permutation(len(y))
    learner = BatchMultiKT(bank, MultiKTConfig())
    probe = rng.normal(size=(10, 6)) * 2.0
    for t, i in enumerate(order):
        learner.learn_one(X[i], str(y[i]))
        seen = order[: t + 1]
        if len(set(y[seen])) >= 2 and t % 4 == 0:
            mkt = MultiKTClassifier(bank).fit(X[seen], y[seen])
            cols = [list(mkt.classes_).index(c) for c in learner.classes]
            assert np.allclose(learner.decision_function(probe),
                               mkt.decision_function(probe)[:, cols], atol=1e-9)


def test_sigma_weights_start_equal_for_every_class_under_preselection(prior_world, blobs):
    """With many priors each class pre-selects its own candidates; the σ term must not
    shift one class's score against another's (it did: ones on own candidates only)."""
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
        cfg = PaperConfig(sigma_init=init, multikt=MultiKTConfig(top_k=5, min_prior_auc=None,
                                                                  min_prior_z=None))
        h = PaperHybrid(big, cfg).partial_fit(Xn, [str(v) for v in yn])
        scores[init] = h.decision_function(probe)
        assert len(h.active_priors) > 5  # the classes did pick different candidates
    sigma_term = scores["ones"] - scores["zeros"]
    assert np.allclose(sigma_term, sigma_term[:, :1], atol=1e-12)
    assert np.abs(sigma_term).max() > 0.1  # the term is there, just class-independent


