"""The no-transfer baseline: kernel PA-I one-vs-all from a zero model (the paper's baseline).

With a linear kernel this is the primal PA-I ``w ← w + θ y x`` without intercept, i.e.
scikit-learn's ``SGDClassifier(loss="hinge", penalty=None, learning_rate="pa1", eta0=1,
fit_intercept=False)`` one-vs-all. A class first seen at sample t gets the negative
updates it would have received from samples 1..t-1 had it existed from the start (what
a PA told all classes in advance does). Its options are fixed: see :data:`PA_OPTIONS`.
"""



from typing import Any

import numpy as np

from transfer_learner.kernels import Kernel
from transfer_learner.online_base import OnlineLearner
from transfer_learner.validation import FloatArray

PA_OPTIONS: dict[str, Any] = {"eta": 1.0, "multiclass": "ova", "replay_new_classes": True}
"""What the baseline does, as saved with a no-transfer task: PA-I step cap η = 1,
one-vs-all, new classes replayed."""


class KernelPA(OnlineLearner):
    """No-transfer kernel PA-I (Crammer et al. 2006): ``f_c = Σ_i A_ic k(x_i, ·)``, from zero."""

    def __init__(self, kernel: Kernel, n_features: int) -> None:
        super().__init__(kernel, n_features, PA_OPTIONS["eta"])

    def decision_function(self, X: FloatArray) -> FloatArray:
        """Scores (m, n_classes); zeros before any sample."""
        return self._expansion(X)

    def _replay(self, c: int) -> None:
        """Negative updates of a new class c from all stored samples, in their order."""
        n = self._n
        if n == 0:
            return
        Xs = self._X[:n]
        omega = self.kernel(Xs)
        diag = self.kernel.diagonal(Xs)
        col = np.zeros(n)
        for i in range(n):
            f = float(omega[i, :i] @ col[:i])
            loss = max(0.0, 1.0 + f)
            if diag[i] > 0.0 and loss > 0.0:
                col[i] = -min(self.eta, loss / float(diag[i]))
        self._A[:n, c] = col

    def learn_one(self, x: FloatArray, label: str, return_prediction: bool = False) -> str | None:
        """One PA-I step (a new label first opens a class with a replayed model).

        The prediction before the step is the argmax of the scores the step computes
        anyway (over the classes that existed before it), so asking for it costs nothing.
        """
        xsq = float(x @ x)
        krow = self._krow(x, xsq)
        c = self._index.get(label)
        fm: FloatArray | None = None
        pred: str | None = None
        if c is not None or (return_prediction and self._classes):
            fm = krow @ self._A[: self._n, : len(self._classes)]
            if return_prediction:
                pred = self._classes[int(np.argmax(fm))]
        if c is None:
            c = self._open_class(label)
            self._replay(c)
            fm = krow @ self._A[: self._n, : len(self._classes)]
        assert fm is not None
        M = len(self._classes)
        coef = self._pa_coefficients(fm, c, self.kernel.self_value(xsq), "ova")
        i = self._store(x, xsq, c)
        self._A[i, :M] = coef
        return pred
