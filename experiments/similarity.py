"""Texture similarity by EM clustering, the paper's Fig. 4 (docs/method.md section 5).

A Gaussian mixture (scikit-learn, EM) with one component per texture is fitted on the
training descriptors of all textures, prior and new, without labels; components are
mapped to textures by the Hungarian assignment that maximises agreement on the
training set; the confusion matrix counts the held-out trials. A new texture is
dissimilar to the priors when, in the confusion matrix, no prior trial is assigned
to it and none of its trials is assigned to a prior.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linear_sum_assignment
from sklearn.mixture import GaussianMixture
from transfer_learner.standardize import Standardizer

from experiments.errors import ProtocolError

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


@dataclass(frozen=True)
class GMMOptions:
    """EM options; diagonal covariances because each texture has fewer trials than dims."""

    covariance_type: str = "diag"
    reg_covar: float = 1e-3
    n_init: int = 3
    max_iter: int = 500


def cluster_confusion(
    X_train: FloatArray,
    y_train: IntArray,
    X_test: FloatArray,
    y_test: IntArray,
    n_textures: int,
    seed: int,
    options: GMMOptions | None = None,
) -> IntArray:
    """Confusion counts (true texture, assigned texture) of the held-out trials."""
    opt = options or GMMOptions()
    if X_train.shape[0] < n_textures:
        raise ProtocolError(
            f"{X_train.shape[0]} training trials are too few for {n_textures} mixture components"
        )
    std = Standardizer.fit(X_train)
    gmm = GaussianMixture(
        n_components=n_textures,
        covariance_type=opt.covariance_type,
        reg_covar=opt.reg_covar,
        n_init=opt.n_init,
        max_iter=opt.max_iter,
        random_state=seed,
    ).fit(std.transform(X_train))
    comp_train = np.asarray(gmm.predict(std.transform(X_train)), dtype=np.int64)
    agreement = np.zeros((n_textures, n_textures))
    np.add.at(agreement, (y_train, comp_train), 1.0)
    rows, cols = linear_sum_assignment(-agreement)
    texture_of = np.empty(n_textures, dtype=np.int64)
    texture_of[cols] = rows
    assigned = texture_of[np.asarray(gmm.predict(std.transform(X_test)), dtype=np.int64)]
    confusion = np.zeros((n_textures, n_textures), dtype=np.int64)
    np.add.at(confusion, (y_test, assigned), 1)
    return confusion


def dissimilar_to_priors(
    confusion: IntArray, labels: Sequence[str], priors: Sequence[str], new: Sequence[str]
) -> list[str]:
    """New textures with no confusion, in either direction, with any prior texture."""
    pos = {lab: i for i, lab in enumerate(labels)}
    p = [pos[c] for c in priors]
    out = []
    for c in new:
        j = pos[c]
        if confusion[p, j].sum() == 0 and confusion[j, p].sum() == 0:
            out.append(c)
    return out


def prior_confusion_mass(
    confusion: IntArray, labels: Sequence[str], priors: Sequence[str], new: Sequence[str]
) -> dict[str, int]:
    """Per new texture: held-out trials confused with priors, both directions."""
    pos = {lab: i for i, lab in enumerate(labels)}
    p = [pos[c] for c in priors]
    return {c: int(confusion[p, pos[c]].sum() + confusion[pos[c], p].sum()) for c in new}
