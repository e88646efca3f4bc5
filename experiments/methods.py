"""The learners the experiments compare: the library defaults and named variants of them.

``hybrid`` and ``no_transfer`` are what :class:`LearnerConfig` holds by default (the exact
online Multi-KT learner and the no-transfer PA), built from trained priors exactly as
:meth:`TransferLearner.reset_task` builds them. The variants are fixed configurations (so
their curves do not move when a default changes) of the library's learner, of the paper's
hybrid (:class:`~experiments.paper_hybrid.PaperHybrid`: Multi-KT once, then PA-I steps) or
of the class-weighted batch Multi-KT (:class:`~experiments.paper_hybrid.BatchMultiKT`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from typing import Any

from transfer_learner.hybrid import HybridConfig, HybridLearner
from transfer_learner.learner import LearnerConfig
from transfer_learner.multikt import MultiKTConfig
from transfer_learner.online_base import OnlineLearner
from transfer_learner.pa import PA_OPTIONS, KernelPA

from experiments.errors import ExperimentError
from experiments.paper_hybrid import BatchMultiKT, PaperConfig, PaperHybrid
from experiments.protocol import TrainedPriors


@dataclass(frozen=True)
class BatchConfig:
    """A batch Multi-KT re-solved on all samples at every sample (class weights allowed)."""

    multikt: MultiKTConfig
    C: float | None = None


LearnerOptions = HybridConfig | PaperConfig | BatchConfig | None
"""Which learner a method builds: the library's (HybridConfig), the paper's hybrid
(PaperConfig), the batch Multi-KT (BatchConfig) or the no-transfer PA (None)."""


@dataclass(frozen=True)
class MethodSpec:
    """A named learner configuration and why it is in the comparison."""

    name: str
    description: str
    config: LearnerOptions

    def build(self, priors: TrainedPriors) -> OnlineLearner:
        """A fresh task learner on these priors (the priors' kernel, as reset_task does)."""
        cfg = self.config
        if cfg is None:
            return KernelPA(priors.model.kernel, priors.model.n_features)
        if isinstance(cfg, HybridConfig):
            return HybridLearner(priors.bank, cfg)
        if isinstance(cfg, PaperConfig):
            return PaperHybrid(priors.bank, cfg)
        return BatchMultiKT(priors.bank, cfg.multikt, cfg.C)

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly description (kind, options)."""
        cfg = self.config
        if cfg is None:
            return {"kind": "no_transfer_pa", "description": self.description,
                    "options": dict(PA_OPTIONS)}
        kind = {HybridConfig: "hybrid", PaperConfig: "paper_hybrid",
                BatchConfig: "batch_multikt"}[type(cfg)]
        return {"kind": kind, "description": self.description, "options": asdict(cfg)}


PAPER_HYBRID = PaperConfig(
    eta=1.0,
    multiclass="ova",
    sigma_init="ones",
    sigma_scale=1.0,
    C=None,
    multikt=MultiKTConfig(radius=1.0, class_balance=True),
)
"""The paper's hybrid: Multi-KT on the first sample of each class, then PA-I steps on
x' = (phi(x), sigma(x)) with weight 1 on every sigma feature and eta = 1 (method.md section 3);
the library's negative-transfer guard stays on, as in every hybrid here."""


def default_methods(config: LearnerConfig | None = None) -> tuple[MethodSpec, MethodSpec]:
    """(hybrid, no_transfer) with the library's current defaults."""
    cfg = config or LearnerConfig()
    return (
        MethodSpec("hybrid", "the hybrid with the library defaults (LearnerConfig().hybrid)",
                   cfg.hybrid),
        MethodSpec("no_transfer", "kernel PA-I from zero (eta 1, one-vs-all), the paper's "
                   "baseline", None),
    )


def _variants() -> dict[str, MethodSpec]:
    p = PAPER_HYBRID
    no_guard = replace(p.multikt, min_prior_auc=None, min_prior_z=None)
    dflt = LearnerConfig().hybrid
    specs = [
        MethodSpec("paper", "the paper's hybrid: Multi-KT once, then PA-I steps, "
                   "sigma weights 1", p),
        MethodSpec("paper_sigma_lambda",
                   "paper, sigma weights initialised to lambda (method.md choice)",
                   replace(p, sigma_init="lambda")),
        MethodSpec("paper_sigma_zeros_s0.1",
                   "paper, sigma weights 0 and sigma scale 0.1 (PA learns the sigma part)",
                   replace(p, sigma_init="zeros", sigma_scale=0.1)),
        MethodSpec("paper_crammer", "paper with Crammer's multiclass PA instead of one-vs-all",
                   replace(p, multiclass="crammer")),
        MethodSpec("paper_no_guard", "paper without the negative-transfer guard",
                   replace(p, multikt=no_guard)),
        MethodSpec("refit_each_sample",
                   "paper's Multi-KT (class-balanced, radius 1) re-solved on all samples so "
                   "far at every sample (no PA steps)", BatchConfig(p.multikt)),
        MethodSpec("refit_radius0.5", "refit_each_sample with the lambda ball radius 0.5",
                   BatchConfig(replace(p.multikt, radius=0.5))),
        MethodSpec("default_no_guard", "the library default hybrid without the guard",
                   replace(dflt, multikt=replace(dflt.multikt, min_prior_auc=None,
                                                 min_prior_z=None))),
        MethodSpec("batch_lssvm",
                   "batch reference without prior models: the default's LS-SVM (lambda = 0, "
                   "same class weighting) on all samples so far, the priors' kernel and C",
                   replace(dflt, multikt=replace(dflt.multikt, optimize_lambda=False))),
    ]
    return {s.name: s for s in specs}


VARIANTS: dict[str, MethodSpec] = _variants()


def variants(names: tuple[str, ...]) -> tuple[MethodSpec, ...]:
    """The named variants, in the given order."""
    unknown = [n for n in names if n not in VARIANTS]
    if unknown:
        raise ExperimentError(f"unknown variant(s) {unknown}; known: {sorted(VARIANTS)}")
    return tuple(VARIANTS[n] for n in names)
