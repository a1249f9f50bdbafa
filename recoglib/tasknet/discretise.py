"""Discretisation of the grasp features into the states of Madry et al. (2012), Table I.

``task`` (5 states) and ``obcl`` (7) are discrete already. Every other feature is a vector
(:data:`recoglib.tasknet.grasps.FEATURE_COLUMNS`) and is quantised by k-means on its own
(scikit-learn ``KMeans``, ``n_init=10``, seeded): the columns are standardised (zero mean, unit
standard deviation over the database), clustered into the number of states of Table I
(:data:`STATES`), and a vector's state is the index of its nearest cluster centre. The states
are numbered in increasing order of their centre's first coordinate, so that the numbering does
not depend on the order in which k-means found them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from sklearn.cluster import KMeans

from recoglib.tasknet.grasps import FEATURE_COLUMNS
from recoglib.tasknet.labels import TASKS
from recoglib.tasknet.models import TASKNET_CATEGORIES

__all__ = ["STATES", "Discretiser", "fit_discretiser"]

STATES: dict[str, int] = {
    "task": 5,
    "obcl": 7,
    "size": 6,
    "dir": 15,
    "pos": 17,
    "fcon": 3,
    "pshcv": 3,
    "coc": 8,
    "fvol": 4,
}
"""Number of states of every network variable (Table I)."""


@dataclass(frozen=True)
class Discretiser:
    """Per feature: the standardisation (``mean``, ``scale``) and the cluster ``centres``
    (standardised units), states ordered as in the module docstring; ``seed`` of the fit."""

    mean: dict
    scale: dict
    centres: dict
    seed: int

    @property
    def state_names(self) -> dict[str, list]:
        """The states of every network variable: task and category names, cluster indices of the features."""
        names = {"task": list(TASKS), "obcl": list(TASKNET_CATEGORIES)}
        names.update({f: list(range(len(c))) for f, c in self.centres.items()})
        return names

    def states_of(self, feature: str, values) -> np.ndarray:
        """The state of every row of ``values`` (N x dim of ``feature``): nearest centre."""
        if feature not in self.centres:
            raise ValueError(f"unknown feature {feature!r}; expected one of {list(self.centres)}")
        v = np.atleast_2d(np.asarray(values, dtype=float))
        dim = self.centres[feature].shape[1]
        if v.shape[1] != dim:
            raise ValueError(f"feature {feature!r} has {dim} dimensions, got values of shape {v.shape}")
        if not np.all(np.isfinite(v)):
            raise ValueError(f"values of feature {feature!r} must be finite")
        z = (v - self.mean[feature]) / self.scale[feature]
        d = ((z[:, None, :] - self.centres[feature][None]) ** 2).sum(-1)
        return np.argmin(d, axis=1)

    def centre_values(self, feature: str) -> np.ndarray:
        """The cluster centres of ``feature`` in the feature's own units (states x dim)."""
        return self.centres[feature] * self.scale[feature] + self.mean[feature]

    def transform(self, cases: pd.DataFrame) -> pd.DataFrame:
        """The network's data: one column per variable of Table I (task, obcl names; feature states)."""
        bad_t = sorted(set(cases["task"]) - set(TASKS))
        bad_c = sorted(set(cases["category"]) - set(TASKNET_CATEGORIES))
        if bad_t or bad_c:
            raise ValueError(f"unknown tasks {bad_t} or categories {bad_c} in the cases")
        out = {"task": cases["task"].to_numpy(), "obcl": cases["category"].to_numpy()}
        for f, cols in FEATURE_COLUMNS.items():
            out[f] = self.states_of(f, cases[list(cols)].to_numpy())
        return pd.DataFrame(out)


def fit_discretiser(cases: pd.DataFrame, seed: int = 0, states: dict[str, int] | None = None) -> Discretiser:
    """Fit the per-feature k-means of the module docstring on the database cases."""
    states = dict(STATES if states is None else states)
    mean, scale, centres = {}, {}, {}
    for f, cols in FEATURE_COLUMNS.items():
        missing = [c for c in cols if c not in cases.columns]
        if missing:
            raise ValueError(f"cases lack the columns {missing} of feature {f!r}")
        x = cases[list(cols)].to_numpy(dtype=float)
        if not np.all(np.isfinite(x)):
            raise ValueError(f"feature {f!r} has non-finite values in the cases")
        k = states[f]
        if len(np.unique(x, axis=0)) < k:
            raise ValueError(f"feature {f!r} has fewer distinct values than its {k} states")
        m, s = x.mean(0), x.std(0)
        s = np.where(s > 0, s, 1.0)
        km = KMeans(n_clusters=k, n_init=10, random_state=seed).fit((x - m) / s)
        c = km.cluster_centers_
        c = c[np.lexsort(c.T[::-1])]
        mean[f], scale[f], centres[f] = m, s, c
    return Discretiser(mean=mean, scale=scale, centres=centres, seed=seed)
