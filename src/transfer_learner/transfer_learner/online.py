"""The task learners the façade runs after the priors: one import place for both.

:class:`HybridLearner` (the transfer learner: exact online Multi-KT,
:mod:`transfer_learner.hybrid`) and :class:`KernelPA` (the no-transfer baseline,
:mod:`transfer_learner.pa`) share the sample store of :mod:`transfer_learner.online_base`.
"""

from transfer_learner.hybrid import HybridConfig, HybridLearner
from transfer_learner.pa import PA_OPTIONS, KernelPA

__all__ = ["PA_OPTIONS", "HybridConfig", "HybridLearner", "KernelPA"]
