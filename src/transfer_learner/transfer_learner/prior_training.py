"""Training the prior LS-SVMs for the façade: the request's grids checked, the (γ, C) search
run on standardised descriptors, and the result refused unless it is finite and beats chance.

Pure functions of their arguments: the façade checks phases and names, installs what these
return, and adds the store's load-back check.
"""

# ruff: noqa: RUF002 -- maths notation (Greek)

from collections.abc import Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np

from transfer_learner.errors import (
    ClassCountError,
    ConfigError,
    SizeLimitError,
    UnusableModelError,
)
from transfer_learner.lssvm import (
    SELECTIONS,
    LSSVMGridSearch,
    LSSVMModel,
    Progress,
    Selection,
    chance_accuracy,
    check_cs,
    check_gammas,
)
from transfer_learner.settings import KFOLD_FOLDS, KFOLD_SEED, MAX_GRID
from transfer_learner.standardize import Metric, Standardizer
from transfer_learner.state import PriorTrainingResult
from transfer_learner.validation import FloatArray

Grid = tuple[float, ...] | None
"""A checked grid; None: the grid search's own default."""
CHANCE_MARGIN = 0.02
"""Priors must beat chance (max(1/K, largest class share)) by this much in selection accuracy."""


def checked_grids(gammas: Sequence[float] | None, cs: Sequence[float] | None
                  ) -> tuple[Grid, Grid]:
    """The request's γ and C grids, each in its range and at most MAX_GRID values."""
    out: list[Grid] = []
    for name, grid in (("gammas", gammas), ("cs", cs)):
        if grid is None or len(grid) == 0:
            out.append(None)
            continue
        arr = check_gammas(grid) if name == "gammas" else check_cs(grid)
        if arr.size > MAX_GRID:
            raise SizeLimitError(f"{name} has {arr.size} values, limit {MAX_GRID}")
        out.append(tuple(arr.tolist()))
    return out[0], out[1]


@dataclass(frozen=True)
class PriorSearch:
    """How one prior training chooses (γ, C): the grids and the selection rule, checked here.

    A grid None or empty means the grid search's own default; ``selection`` None or "" the
    learner's configured rule. Built from a request, so a bad grid is refused before any
    sample is looked at.
    """

    gammas: Sequence[float] | None = None
    """Candidate RBF kernel parameters (on standardised descriptors)."""
    cs: Sequence[float] | None = None
    """Candidate regularisations C."""
    selection: str | None = None
    """"loo" (leave-one-out) or "kfold"."""

    def __post_init__(self) -> None:
        if self.selection and self.selection not in SELECTIONS:
            raise ConfigError(f"selection must be one of {SELECTIONS}, got {self.selection!r}")
        gammas, cs = checked_grids(self.gammas, self.cs)
        object.__setattr__(self, "gammas", gammas)
        object.__setattr__(self, "cs", cs)
        object.__setattr__(self, "selection", self.selection or None)

    def rule(self, default: Selection) -> Selection:
        """The selection rule, ``default`` where the request named none."""
        return cast(Selection, self.selection or default)  # one of SELECTIONS: checked above


def fit_priors(X: FloatArray, labels: Sequence[str], metric: Metric, selection: Selection,
               request: PriorSearch, progress: Progress | None = None
               ) -> tuple[Standardizer, LSSVMModel, PriorTrainingResult]:
    """Standardise on the prior samples and search (γ, C) by LOO or k-fold, then refit."""
    n_classes = len(set(labels))
    if n_classes < 2:
        raise ClassCountError(f"prior training needs at least two classes, got {n_classes}")
    if selection == "kfold" and X.shape[0] < KFOLD_FOLDS:
        raise ClassCountError(f"{X.shape[0]} samples are too few for {KFOLD_FOLDS}-fold CV")
    standardizer = Standardizer.fit(X, labels=list(labels), metric=metric)
    search = LSSVMGridSearch(
        gammas=request.gammas, cs=request.cs, selection=selection,
        n_folds=KFOLD_FOLDS, random_state=KFOLD_SEED,
    ).fit(standardizer.transform(X), np.asarray(labels, dtype=np.str_), progress)
    result = PriorTrainingResult(
        priors=search.model_.classes, gamma=search.gamma_, C=search.C_,
        selection_accuracy=search.score_, n_samples=X.shape[0], selection=selection,
    )
    return standardizer, search.model_, result


def check_skill(model: LSSVMModel, result: PriorTrainingResult, labels: Sequence[str],
                require_skill: bool, kept: str) -> None:
    """Refuse non-finite priors, and (with ``require_skill``) priors no better than chance;
    ``kept`` says in the message what the learner keeps instead."""
    what = f"gamma={result.gamma:.4g}, C={result.C:.4g}"
    parts = [model.alpha, model.bias] + [a for a in (model.loo_auc, model.loo_auc_z)
                                         if a is not None]
    if not all(np.isfinite(a).all() for a in parts):
        raise UnusableModelError(
            f"training with {what} gave non-finite model coefficients (a numerically "
            f"singular system): choose other gammas/cs; {kept}"
        )
    classes, y_idx = np.unique(np.asarray(labels, dtype=np.str_), return_inverse=True)
    k = int(classes.shape[0])
    chance = chance_accuracy(y_idx.astype(np.int64), k)
    if require_skill and not result.selection_accuracy > chance + CHANCE_MARGIN:
        basis = "1/K" if chance <= 1.0 / k + 1e-12 else "the largest class's share"
        raise UnusableModelError(
            f"priors reach {result.selection} accuracy {result.selection_accuracy:.2f} (best "
            f"{what}), no better than chance ({chance:.2f}, {basis}) for {k} classes: check "
            f"the labels and the features (constant or mislabelled?) and the gammas/cs "
            f"grids; {kept}"
        )
