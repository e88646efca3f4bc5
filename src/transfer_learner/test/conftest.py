"""Shared synthetic problems for the transfer_learner tests."""



import numpy as np
import pytest
from threadpoolctl import threadpool_limits
from transfer_learner.learner import LearnerConfig, TransferLearner
from transfer_learner.lssvm import LSSVMGridSearch
from transfer_learner.online import HybridConfig
from transfer_learner.priors import PriorBank


def blobs(centres, n_per, rng, spread=1.0, prefix="c"):
    """Gaussian blobs around the given centres, labelled prefix+index."""
    X = np.vstack([c + spread * rng.normal(size=(n_per, centres.shape[1])) for c in centres])
    y = np.repeat([f"{prefix}{i}" for i in range(len(centres))], n_per)
    return X, y


def small_learner(method="hybrid", n_task=10, seed=0, hybrid=None, metric="standard"):
    """A façade with 4 trained priors in 5-D and n_task samples of 4 new classes, and 25
    probe points: the learner every store test saves and loads."""
    rng = np.random.default_rng(seed)
    centres = rng.normal(size=(8, 5)) * 3.0
    learner = TransferLearner(LearnerConfig(hybrid=hybrid or HybridConfig(), metric=metric))
    X = np.vstack([centres[c] + rng.normal(size=(12, 5)) for c in range(4)])
    learner.add_prior_samples(X, [f"p{c}" for c in range(4) for _ in range(12)],
                              [f"d{i}" for i in range(5)])
    learner.train_priors(gammas=(0.02, 0.1), cs=(1.0, 10.0))
    learner.reset_task(method)
    for t in range(n_task):
        c = 4 + t % 4
        learner.add_sample(centres[c] + rng.normal(size=5), f"new-{c}")
    return learner, rng.normal(size=(25, 5)) * 3.0


@pytest.fixture(autouse=True, scope="module")
def _single_threaded_blas():
    """Small matrices: BLAS threads only contend for the cores (10x slower on 2 busy cores)."""
    with threadpool_limits(limits=1, user_api="blas"):
        yield


@pytest.fixture(name="blobs")
def blobs_fixture():
    """The blob generator, for tests that draw their own samples."""
    return blobs


@pytest.fixture(scope="session")
def prior_world():
    """Ten prior textures and six new ones in 6-D; new textures 0..2 equal priors 1, 3, 5."""
    rng = np.random.default_rng(42)
    centres = rng.normal(size=(16, 6)) * 2.5
    Xp, yp = blobs(centres[:10], 30, rng, prefix="p")
    search = LSSVMGridSearch(gammas=[0.05, 0.1, 0.2], cs=[1.0, 10.0, 100.0]).fit(Xp, yp)
    bank = PriorBank([search.model_])
    new_centres = np.vstack([centres[[1, 3, 5]], centres[10:13]])
    return {"centres": centres, "new_centres": new_centres, "bank": bank, "search": search}


@pytest.fixture(name="small_learner")
def small_learner_fixture():
    """The store tests' learner factory."""
    return small_learner
