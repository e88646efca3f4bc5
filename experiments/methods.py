"""The learners the experiments compare: the library defaults and named variants of them.

Every method is a configuration of the library's learners (``HybridConfig`` for the
hybrid; the no-transfer PA has fixed options), built from trained priors exactly as
:meth:`TransferLearner.reset_task` builds the task learner. ``hybrid`` and
``no_transfer`` are whatever :class:`LearnerConfig` holds by default; the variants are
fixed configurations, so their curves do not move when a default changes.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from typing import Any

from transfer_learner.learner import LearnerConfig
from transfer_learner.multikt import MultiKTConfig
from transfer_learner.online import PA_OPTIONS, HybridConfig, HybridLearner, KernelPA

from experiments.errors import ExperimentError
from experiments.protocol import TrainedPriors


@dataclass(frozen=True)
class MethodSpec:
    """A named learner configuration and why it is in the comparison (None: the no-transfer PA)."""

    name: str
    description: str
    config: HybridConfig | None

    def build(self, priors: TrainedPriors) -> HybridLearner | KernelPA:
        """A fresh task learner on these priors (the priors' kernel, as reset_task does)."""
        if self.config is None:
            return KernelPA(priors.model.kernel, priors.model.n_features)
        return HybridLearner(priors.bank, self.config)

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly description (kind, options)."""
        if self.config is None:
            return {"kind": "no_transfer_pa", "description": self.description,
                    "options": dict(PA_OPTIONS)}
        return {"kind": "hybrid", "description": self.description,
                "options": asdict(self.config)}


PAPER_HYBRID = HybridConfig(
    eta=1.0,
    multiclass="ova",
    sigma_init="ones",
    sigma_scale=1.0,
    init_in_margin=True,
    refit_each_sample=False,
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
                   "paper, Multi-KT re-run on all samples so far before each use (no PA steps)",
                   replace(p, refit_each_sample=True)),
        MethodSpec("refit_radius0.5", "refit_each_sample with the lambda ball radius 0.5",
                   replace(p, refit_each_sample=True,
                           multikt=replace(p.multikt, radius=0.5))),
        MethodSpec("default_no_guard", "the library default hybrid without the guard",
                   replace(dflt, multikt=replace(dflt.multikt, min_prior_auc=None,
                                                 min_prior_z=None))),
        MethodSpec("batch_lssvm",
                   "batch reference without prior models: the default's LS-SVM (lambda = 0, "
                   "same class weighting) on all samples so far, the priors' kernel and C",
                   replace(dflt, sigma_init="zeros",
                           multikt=replace(dflt.multikt, optimize_lambda=False))),
    ]
    return {s.name: s for s in specs}


VARIANTS: dict[str, MethodSpec] = _variants()


def variants(names: tuple[str, ...]) -> tuple[MethodSpec, ...]:
    """The named variants, in the given order."""
    unknown = [n for n in names if n not in VARIANTS]
    if unknown:
        raise ExperimentError(f"unknown variant(s) {unknown}; known: {sorted(VARIANTS)}")
    return tuple(VARIANTS[n] for n in names)
