"""Whether a descriptor is of a texture the task was never taught: the unknown score.

The score is the winning class's decision value, ``max_c f_c(x)``. Every class model of
the task learner is a one-vs-all LS-SVM regression of the ±1 labels of *all* task samples
(docs/method.md section 2): near the samples of class c, ``f_c`` is close to +1; a
descriptor far from every taught class gets no class near +1 (each model falls back to its
bias and prior terms, which were fitted so the other classes' samples score −1). So a low
top score means "no taught class claims this", and ``unknown`` is ``score <
unknown_threshold``.

It was chosen on seed 1 of ``experiments/open_set.py`` (real data and the simulator: the
task is taught 7 of 10 new materials, the other 3 are the unknowns) against the top-1 minus
top-2 margin and the kernel-space familiarity ``max_i k(x, x_i)`` to the task samples: the
top score has the highest AUROC at every t on real data; on the simulator the familiarity is
ahead up to t = 4 (0.89 against 0.87 at t = 1) and level with it from t = 5.
docs/results.md ("Open-set recognition") has the figures on seed 0.

The default threshold is in the units of the hybrid learner's scores (LS-SVM outputs,
targets ±1). The no-transfer PA's scores have another scale: with ``method =
no_transfer`` set ``unknown_threshold`` from its own scores.
"""

# ruff: noqa: RUF002 -- maths notation of docs/method.md (Greek)

import numpy as np

from transfer_learner.validation import FloatArray

DEFAULT_UNKNOWN_THRESHOLD = -0.35
"""Top score below which a descriptor is unknown. Chosen on seed 1 of the real-data open-set
run as the largest threshold (0.05 steps) that flags at most 5 % of the taught materials'
test trials averaged over t = 1..10 (the old 0.0 flagged 33 % of them at t = 1, 11 % over
t = 1..10); docs/results.md, "Open-set recognition", has the seed-0 figures."""


def unknown_score(scores: FloatArray) -> FloatArray:
    """The unknown score of each row of class scores (m, n_classes): its top value, (m,).

    Low means unfamiliar; a descriptor is unknown when its score is below the threshold.
    """
    out: FloatArray = np.max(scores, axis=-1)
    return out
