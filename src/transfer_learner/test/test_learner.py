

import itertools

import numpy as np
import pytest
from transfer_learner.codec import encode
from transfer_learner.errors import (
    ClassCountError,
    ConfigError,
    LabelError,
    LearnerError,
    NameMismatchError,
    NonFiniteError,
    PhaseError,
    ShapeError,
    SizeLimitError,
)
from transfer_learner.learner import LearnerConfig, PriorSearch, TransferLearner
from transfer_learner.online import HybridLearner, KernelPA

from transfer_learner import learner as learner_module

NAMES = [f"f{i}" for i in range(6)]


@pytest.fixture
def data(blobs):
    """Five prior classes of 15 samples in 6-D (raw units: x 10 + 50), and three training
    samples of each of four new classes."""
    rng = np.random.default_rng(0)
    centres = rng.normal(size=(9, 6)) * 3.0
    Xp, yp = blobs(centres[:5], 15, rng, prefix="p")
    new = [(centres[c] + rng.normal(size=6)) * 10.0 + 50.0 for c in range(5, 9) for _ in range(3)]
    new_labels = [f"n{c}" for c in range(5, 9) for _ in range(3)]
    return Xp * 10.0 + 50.0, [str(v) for v in yp], new, new_labels


def snapshot(learner):
    arrays, meta = encode(learner.snapshot())
    return {k: v.copy() for k, v in arrays.items()}, meta, learner.status()


def assert_unchanged(learner, before):
    arrays, meta, status = snapshot(learner)
    assert meta == before[1]
    assert status == before[2]
    assert arrays.keys() == before[0].keys()
    for k, v in arrays.items():
        assert np.array_equal(v, before[0][k]), k


def trained(data, **cfg):
    Xp, yp, _, _ = data
    learner = TransferLearner(LearnerConfig(**cfg))
    learner.add_prior_samples(Xp, yp, NAMES)
    learner.train_priors(gammas=(0.002, 0.01, 0.05), cs=(1.0, 10.0))
    return learner


def test_phases_and_a_full_run(data):
    Xp, yp, new, new_labels = data
    learner = TransferLearner()
    assert learner.phase == "collecting_priors"
    assert learner.add_prior_samples(Xp[:40], yp[:40], NAMES) == 40
    assert learner.add_prior_samples(Xp[40:], yp[40:]) == 75
    result = learner.train_priors(gammas=[0.002, 0.01, 0.05], cs=[1.0, 10.0])
    assert learner.phase == "priors_trained"
    assert result.priors == tuple(f"p{c}" for c in range(5))
    assert result.gamma in (0.002, 0.01, 0.05)
    assert result.C in (1.0, 10.0)
    assert result.n_samples == 75
    assert result.selection == "loo"
    assert result.selection_accuracy > 0.9
    learner.reset_task()
    assert learner.phase == "task"
    assert isinstance(learner.task_learner, HybridLearner)
    versions = [learner.model_version]
    outcomes = []
    for x, lab in zip(new, new_labels, strict=True):
        outcomes.append(learner.add_sample(x, lab, NAMES))
        versions.append(learner.model_version)
    assert outcomes[0].predicted_label == ""
    assert outcomes[0].new_class
    assert [o.new_class for o in outcomes].count(True) == 4
    assert outcomes[-1].n_samples == 12
    assert all(b > a for a, b in itertools.pairwise(versions))
    answer = learner.classify(new[-1], NAMES)
    assert answer.label == "n8"
    assert answer.classes == ("n5", "n6", "n7", "n8")
    assert len(answer.scores) == 4
    assert 0.25 < answer.confidence <= 1.0
    assert answer.priors == result.priors
    assert len(answer.prior_weights) == 5
    assert np.linalg.norm(answer.prior_weights) <= 1.0 + 1e-9
    status = learner.status()
    assert status["phase"] == "task"
    assert status["samples_per_class"] == [3, 3, 3, 3]
    assert status["descriptor_dim"] == 6
    assert status["descriptor_names"] == NAMES
    learner.reset_task("no_transfer")
    assert isinstance(learner.task_learner, KernelPA)
    assert learner.status()["classes"] == []
    learner.add_sample(new[0], new_labels[0])
    assert learner.classify(new[0]).priors == ()


def test_wrong_phase_errors(data):
    _, _, new, _ = data
    learner = TransferLearner()
    with pytest.raises(PhaseError, match="train_priors first"):
        learner.reset_task()
    with pytest.raises(PhaseError, match="reset_task first"):
        learner.add_sample(new[0], "a")
    with pytest.raises(PhaseError):
        learner.classify(new[0])
    with pytest.raises(ClassCountError, match="no prior samples"):
        learner.train_priors()
    learner = trained(data)
    with pytest.raises(PhaseError):
        learner.classify(new[0])
    learner.reset_task()
    with pytest.raises(ClassCountError, match="no classes yet"):
        learner.classify(new[0])


def test_every_bad_request_changes_nothing(data):
    Xp, yp, new, new_labels = data
    learner = trained(data)
    learner.reset_task()
    for x, lab in zip(new[:5], new_labels[:5], strict=True):
        learner.add_sample(x, lab)
    before = snapshot(learner)
    bad_calls = [
        (ShapeError, lambda: learner.add_sample(new[0][:5], "n5")),
        (NonFiniteError, lambda: learner.add_sample(np.full(6, np.nan), "n5")),
        (NonFiniteError, lambda: learner.classify(np.array([np.inf, 0, 0, 0, 0, 0]))),
        (LabelError, lambda: learner.add_sample(new[0], "")),
        (LabelError, lambda: learner.add_sample(new[0], "x" * 300)),
        (LabelError, lambda: learner.add_sample(new[0], "bad\nlabel")),
        (NameMismatchError, lambda: learner.add_sample(new[0], "n5", NAMES[::-1])),
        (NameMismatchError, lambda: learner.classify(new[0], NAMES[:5])),
        (NameMismatchError, lambda: learner.add_prior_samples(Xp[:2], yp[:2], list("abcdef"))),
        (ShapeError, lambda: learner.add_prior_samples(Xp[:2, :5], yp[:2])),
        (ShapeError, lambda: learner.add_prior_samples(Xp[:2], yp[:3])),
        (LabelError, lambda: learner.add_prior_samples(Xp[:2], "ab")),
        (ConfigError, lambda: learner.reset_task("transfer")),
        (ConfigError, lambda: learner.train_priors(selection="holdout")),
        (ConfigError, lambda: learner.train_priors(gammas=[-1.0])),
        (ClassCountError, lambda: learner.train_priors(Xp[:15], yp[:15])),
        (ShapeError, lambda: learner.train_priors(Xp)),
        (SizeLimitError, lambda: learner.train_priors(gammas=list(np.arange(1, 500.0)))),
    ]
    for kind, call in bad_calls:
        with pytest.raises(kind):
            call()
        assert_unchanged(learner, before)
    assert issubclass(kind, LearnerError)
    assert issubclass(LearnerError, ValueError)


def test_size_limits(data, monkeypatch):
    Xp, yp, new, _new_labels = data
    for name, value in (("MAX_PRIOR_SAMPLES", 80), ("MAX_TASK_SAMPLES", 4), ("MAX_CLASSES", 2)):
        monkeypatch.setattr(learner_module, name, value)
    learner = TransferLearner(LearnerConfig(max_features=6))
    learner.add_prior_samples(Xp, yp)
    with pytest.raises(SizeLimitError, match="limit of 80"):
        learner.add_prior_samples(Xp[:10], yp[:10])
    with pytest.raises(SizeLimitError, match="features"):
        TransferLearner(LearnerConfig(max_features=5)).add_prior_samples(Xp, yp)
    learner.train_priors(gammas=[0.01], cs=[1.0])
    learner.reset_task()
    learner.add_sample(new[0], "a")
    learner.add_sample(new[3], "b")
    with pytest.raises(SizeLimitError, match="classes"):
        learner.add_sample(new[6], "c")
    learner.add_sample(new[1], "a")
    learner.add_sample(new[4], "b")
    with pytest.raises(SizeLimitError, match=r"holds 4 samples, the most.*not learned.*reset_task"):
        learner.add_sample(new[2], "a")
    assert learner.task_learner.n_samples == 4


def test_names_are_kept_checked_or_optional(data):
    Xp, yp, new, _ = data
    learner = TransferLearner()
    learner.add_prior_samples(Xp, yp)  # no names: only the dimension is checked
    assert learner.descriptor_names is None
    learner.add_prior_samples(Xp[:1], yp[:1], NAMES)  # first names are adopted
    assert learner.descriptor_names == tuple(NAMES)
    with pytest.raises(NameMismatchError, match="name 0"):
        learner.add_prior_samples(Xp[:1], yp[:1], ["g", *NAMES[1:]])
    with pytest.raises(NameMismatchError, match="unique"):
        learner.add_prior_samples(Xp[:1], yp[:1], ["a"] * 6)
    # Training from a new table replaces the names with that table's.
    other = [f"g{i}" for i in range(6)]
    learner.train_priors(Xp, yp, gammas=[0.01], cs=[1.0], names=other)
    assert learner.descriptor_names == tuple(other)
    learner.reset_task()
    learner.add_sample(new[0], "a", other)
    with pytest.raises(NameMismatchError):
        learner.classify(new[0], NAMES)


def test_unknown_flag_and_confidence(data):
    _, _, new, new_labels = data
    learner = trained(data, unknown_threshold=1e6)
    learner.reset_task()
    for x, lab in zip(new, new_labels, strict=True):
        learner.add_sample(x, lab)
    answer = learner.classify(new[0])
    assert answer.unknown
    lenient = trained(data, unknown_threshold=-1e6)
    lenient.reset_task()
    lenient.add_sample(new[0], "a")
    lenient.add_sample(new[3], "b")
    answer = lenient.classify(new[0])
    assert not answer.unknown
    e = np.exp(np.array(answer.scores) - max(answer.scores))
    assert answer.confidence == pytest.approx(1.0 / e.sum())


def test_default_threshold_flags_an_unseen_descriptor_and_not_a_taught_one(data):
    Xp, _, new, new_labels = data
    learner = trained(data)
    learner.reset_task()
    for x, lab in zip(new, new_labels, strict=True):
        learner.add_sample(x, lab)
    taught = learner.classify(new[0])
    assert taught.label == new_labels[0] and not taught.unknown
    far = learner.classify(Xp.mean(axis=0) + 40.0 * Xp.std(axis=0))
    assert far.unknown
    assert max(far.scores) < LearnerConfig().unknown_threshold


def test_prepared_priors_refused_when_samples_changed(data):
    Xp, yp, _, _ = data
    learner = TransferLearner()
    learner.add_prior_samples(Xp, yp)
    prepared = learner.prepare_priors(search=PriorSearch([0.01], [1.0]))
    assert learner.phase == "collecting_priors"  # preparing changes nothing
    learner.add_prior_samples(Xp[:1], yp[:1])
    with pytest.raises(PhaseError, match="changed"):
        learner.commit_priors(prepared)
    fresh = learner.prepare_priors(search=PriorSearch([0.01], [1.0]))
    learner.commit_priors(fresh)
    assert learner.prior_result.n_samples == 76


def test_kfold_selection_and_retraining_ends_the_task(data):
    _Xp, _yp, new, _ = data
    learner = trained(data)
    learner.reset_task()
    learner.add_sample(new[0], "a")
    result = learner.train_priors(selection="kfold", gammas=[0.01], cs=[1.0, 10.0])
    assert result.selection == "kfold"
    assert learner.phase == "priors_trained"


def test_degenerate_prior_data_stays_finite():
    # A constant feature, duplicated samples, a class with one sample (still better than
    # chance, so the priors are accepted).
    X = np.array([[1.0, 5.0, 0.0], [1.0, 5.0, 0.0], [1.0, 5.1, 0.1], [1.0, 6.0, 1.0],
                  [1.0, 6.0, 1.0], [1.0, 6.1, 1.1], [1.0, 9.0, 3.0]])
    learner = TransferLearner()
    learner.add_prior_samples(X, ["a", "a", "a", "b", "b", "b", "c"])
    result = learner.train_priors()
    assert np.isfinite(result.selection_accuracy)
    learner.reset_task()
    out = learner.add_sample(X[0], "n1")
    learner.add_sample(X[0], "n2")
    answer = learner.classify(X[0])
    assert np.all(np.isfinite(answer.scores))
    assert np.isfinite(answer.confidence)
    assert out.predicted_label == ""
