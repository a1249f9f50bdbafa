"""Why taught objects are rejected (chapter 10, issue 25): the reject rule's score compared with
others on the validation tables, and the ceiling no reject rule can pass.

The robot rejects a candidate when eq. 1's margin on eq. 2's log-supports is below the
threshold chosen on the validation tables (:func:`recoglib.capstone.reject_curve`,
:func:`recoglib.capstone.operating_point`). A reject rule can only accept or refuse the category
the categoriser names, so of the taught candidates it names right at most the share whose best
category is right: the **ceiling** (:func:`best_category_ceiling`). Whether another score would
keep the untaught objects out at a smaller cost to the taught ones is measured on the same
validation candidates, each score with the curve and operating point of the margin
(:func:`recoglib.capstone.score_curve`, :func:`recoglib.capstone.operating_point`: the lowest
threshold at which at most the target share of untaught candidates is accepted). The scores
(:data:`REJECT_SCORES`, higher: surer):

- ``"eq. 1 margin"``: the robot's, ``C(x) = log S_j*(x) - max_{j != j*} log S_j(x)`` (nats);
- ``"fused max posterior"``: the largest of eq. 2's normalised supports, ``max_j S_j(x)``;
- ``"nearest training view"``: minus the chi-square distance of the candidate to the nearest
  training view of its best category, the cues' distances weighted by eq. 2's learnt weights
  (:func:`nearest_view_distance`) -- the instance-based test of the open-ended memory of
  chapter 6, on the categoriser's own histograms;
- ``"two looks summed"``: the margin of the log-supports of the object's two looks summed
  (:func:`two_look_sum`; one look where only one was matched), named by the summed best
  category: what a robot that looks twice before it decides would use.

A score that names more taught candidates right at the operating point of one validation seed
helps only if its threshold holds on the other: :func:`cross_seed_table` applies the threshold
chosen on each seed to each other seed. Only the validation tables are read, never the episodes.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from recoglib.capstone.robot import (
    RejectRule,
    RobotKnowledge,
    operating_point,
    score_curve,
    threshold_column,
)
from recoglib.cues.classifiers import confidence
from recoglib.cues.kernels import chi_square_distance
from recoglib.evaluation import UNKNOWN
from recoglib.results import load_results
from recoglib.validation import finite_array, in_range

__all__ = [
    "REJECT_SCORES",
    "best_category_ceiling",
    "candidate_scores",
    "cross_seed_table",
    "nearest_view_distance",
    "reject_score_curves",
    "reject_score_table",
    "training_views",
    "two_look_sum",
    "validation_scores",
]

#: The scores compared (module docstring), each with the unit of its threshold.
REJECT_SCORES = {
    "eq. 1 margin": "nats",
    "fused max posterior": "support",
    "nearest training view": "minus chi-square distance",
    "two looks summed": "nats",
}


def nearest_view_distance(X, best, train_X, train_y, weights, bounds) -> np.ndarray:
    """For each candidate (row of ``X``, histograms of the cues side by side) the distance to the
    nearest training view (rows of ``train_X``, categories ``train_y``) of the category ``best``
    names for it: ``min_t sum_k w_k chi2(x_k, t_k)`` over the cues ``k`` of weight ``w_k > 0``
    (``weights``, eq. 2's), ``x_k`` the columns ``bounds[k] = (a, b)`` of the row."""
    X = finite_array("X", X, ndim=2)
    T = finite_array("train_X", train_X, ndim=2)
    best = np.asarray(best, dtype=object)
    train_y = np.asarray(train_y, dtype=object)
    w = finite_array("weights", weights, ndim=1)
    if X.shape[1] != T.shape[1]:
        raise ValueError(f"X and train_X must be histograms of the same width, got shapes {X.shape} and {T.shape}")
    if best.shape != (len(X),) or train_y.shape != (len(T),):
        raise ValueError(
            f"best must name one category per row of X ({len(X)}) and train_y one per row of train_X "
            f"({len(T)}), got shapes {best.shape} and {train_y.shape}"
        )
    if w.shape != (len(bounds),) or w.min() < 0 or w.sum() <= 0:
        raise ValueError(f"weights must be one non-negative weight per cue ({len(bounds)}), not all 0, got {w}")
    if any(not 0 <= a < b <= X.shape[1] for a, b in bounds):
        raise ValueError(f"bounds must be column ranges (a, b) within X's {X.shape[1]} columns, got {bounds}")
    missing = sorted(set(best.tolist()) - set(train_y.tolist()))
    if missing:
        raise ValueError(f"best names categories with no training view: {missing}")
    D = sum(wk * chi_square_distance(X[:, a:b], T[:, a:b]) for wk, (a, b) in zip(w, bounds) if wk > 0)
    return np.where(best[:, None] == train_y[None, :], D, np.inf).min(axis=1)


def two_look_sum(values, groups) -> np.ndarray:
    """``values`` (n x M, one row per candidate) with each row replaced by the sum of the rows of
    its group (``groups``: one key per row, e.g. the table and object a candidate was matched to,
    so that the object's looks are summed)."""
    V = finite_array("values", values, ndim=2)
    keys = pd.Index([str(g) for g in groups])
    if len(keys) != len(V):
        raise ValueError(f"values must be n x M with one group per row, got shape {V.shape} and {len(keys)} groups")
    codes, uniques = pd.factorize(keys)
    sums = np.zeros((len(uniques), V.shape[1]))
    np.add.at(sums, codes, V)
    return sums[codes]


def candidate_scores(categoriser, X, y, groups, train_X, train_y) -> pd.DataFrame:
    """Every score of :data:`REJECT_SCORES` of the candidates ``X`` (histograms) of categories
    ``y`` (:data:`~recoglib.evaluation.UNKNOWN` for untaught ones) under the fitted ``categoriser``
    (:class:`recoglib.cues.CueCategoriser`): one row per candidate with ``category``, each score
    and the category it names (``<score>: best``). ``groups`` gives each candidate's object (the
    two looks' sum), ``train_X, train_y`` the training views (:func:`training_views`). The two
    looks' log-supports are the logarithms of eq. 2's normalised supports (each look's
    normaliser cancels in the margin)."""
    S = categoriser.predict_proba(X)
    classes = np.asarray(categoriser.classes_, dtype=object)
    best = classes[S.argmax(1)]
    L2 = two_look_sum(np.log(np.maximum(S, 1e-300)), groups)
    distance = nearest_view_distance(X, best, train_X, train_y, categoriser.fusion_.weights_, categoriser.block_bounds_)
    return pd.DataFrame(
        {
            "category": np.asarray(y, dtype=object),
            "eq. 1 margin": categoriser.confidence(X),
            "eq. 1 margin: best": best,
            "fused max posterior": S.max(1),
            "fused max posterior: best": best,
            "nearest training view": -distance,
            "nearest training view: best": best,
            "two looks summed": confidence(L2),
            "two looks summed: best": classes[L2.argmax(1)],
        }
    )


def training_views(categoriser) -> tuple[np.ndarray, np.ndarray]:
    """The training views of the fitted ``categoriser`` (:class:`recoglib.cues.CueCategoriser`),
    ``(X, y)``: the histograms its single-cue SVMs were fitted on, the cues side by side, and
    their categories (:attr:`~recoglib.cues.CueCategoriser.training_categories_`)."""
    X = np.hstack([c.X_fit_ for c in categoriser.classifiers_])
    return X, np.asarray(categoriser.training_categories_, dtype=object)


def validation_scores(knowledge: RobotKnowledge) -> dict:
    """:func:`candidate_scores` of the validation candidates of every validation seed of
    ``knowledge`` (:func:`recoglib.capstone.robot_knowledge`, from the stored tables): seed -> one
    row per candidate, in the order of ``knowledge.validation``, with its ``table`` and ``object``
    (from the stored ``capstone_validation`` rows) besides. ``ValueError`` if the stored rows are
    not the knowledge's candidates."""
    cat = knowledge.categoriser
    train_X, train_y = training_views(cat)
    rows = load_results("capstone_validation")
    out = {}
    for s, (X, y) in knowledge.validation.items():
        seen = rows[rows["validation seed"] == int(s)].sort_values(["table", "look", "candidate"])
        if [str(v) for v in seen["category"]] != [str(v) for v in y]:
            raise ValueError(f"the stored validation rows of seed {s} are not the knowledge's candidates")
        groups = [f"{t}/{o}" for t, o in zip(seen["table"], seen["object"])]
        scores = candidate_scores(cat, X, y, groups, train_X, train_y)
        out[int(s)] = pd.concat(
            [seen[["table", "object"]].reset_index(drop=True), scores.reset_index(drop=True)], axis=1
        )
    return out


def best_category_ceiling(scores: pd.DataFrame, name: str = "eq. 1 margin") -> float:
    """The ceiling (%): the share of taught candidates of ``scores`` (:func:`candidate_scores`)
    whose best category under score ``name`` is right -- what a perfect reject rule, accepting
    exactly those, would name right."""
    _check_name(name)
    taught = scores["category"].astype(str) != UNKNOWN
    if not taught.any():
        raise ValueError("scores must hold taught candidates")
    return 100.0 * float((scores.loc[taught, f"{name}: best"] == scores.loc[taught, "category"]).mean())


def reject_score_curves(scores: pd.DataFrame) -> dict:
    """The reject curve (:func:`recoglib.capstone.score_curve`) of every score of
    :data:`REJECT_SCORES` on the candidates of ``scores`` (:func:`candidate_scores`): name -> curve."""
    return {
        name: score_curve(scores[name], scores[f"{name}: best"], scores["category"], unit=unit)
        for name, unit in REJECT_SCORES.items()
    }


def cross_seed_table(scores_by_seed: dict, max_untaught_accepted: float = RejectRule().max_untaught_accepted):
    """The cross-seed check: for every score, the threshold of its operating point on each
    validation seed (``scores_by_seed``: seed -> :func:`candidate_scores`, at least two seeds)
    applied to every seed; one row per score, seed it was chosen on and seed it is applied to,
    with the ``threshold`` and the shares (%) of taught candidates named right and of untaught
    candidates accepted there."""
    in_range("max_untaught_accepted", max_untaught_accepted, 0.0, 100.0, unit="%")
    if len(scores_by_seed) < 2:
        raise ValueError(f"scores_by_seed must hold at least two validation seeds, got {list(scores_by_seed)}")
    curves = {s: reject_score_curves(scores) for s, scores in scores_by_seed.items()}
    rows = []
    for name in REJECT_SCORES:
        for s in scores_by_seed:
            curve = curves[s][name]
            t = float(operating_point(curve, max_untaught_accepted)[threshold_column(curve)])
            for o, other in scores_by_seed.items():
                unknown = other["category"].astype(str).to_numpy() == UNKNOWN
                accept = other[name].to_numpy() >= t
                right = (other[f"{name}: best"] == other["category"]).to_numpy() & ~unknown
                rows.append(
                    {
                        "score": name,
                        "chosen on seed": int(s),
                        "applied to seed": int(o),
                        "threshold": t,
                        "taught named right %": 100.0 * float((accept & right)[~unknown].mean()),
                        "untaught accepted %": 100.0 * float(accept[unknown].mean()),
                    }
                )
    return pd.DataFrame(rows)


def reject_score_table(scores_by_seed: dict, max_untaught_accepted: float = RejectRule().max_untaught_accepted):
    """Score by seed (``scores_by_seed``: seed -> :func:`candidate_scores`): the shares (%) of taught
    candidates named right and of untaught ones accepted at the score's operating point on the
    seed (at most ``max_untaught_accepted`` % of the untaught accepted), the ceiling
    (:func:`best_category_ceiling`) and, from :func:`cross_seed_table`, the same threshold applied
    to the other seeds: the most untaught accepted and the fewest taught named right there."""
    cross = cross_seed_table(scores_by_seed, max_untaught_accepted)
    rows = []
    for name in REJECT_SCORES:
        for s, scores in scores_by_seed.items():
            mine = cross[(cross["score"] == name) & (cross["chosen on seed"] == s)]
            own = mine[mine["applied to seed"] == s].iloc[0]
            others = mine[mine["applied to seed"] != s]
            rows.append(
                {
                    "score": name,
                    "seed": int(s),
                    "threshold": own["threshold"],
                    "taught named right %": own["taught named right %"],
                    "untaught accepted %": own["untaught accepted %"],
                    "ceiling %": best_category_ceiling(scores, name),
                    "other seed: taught named right %": others["taught named right %"].min(),
                    "other seed: untaught accepted %": others["untaught accepted %"].max(),
                }
            )
    return pd.DataFrame(rows)


def _check_name(name: str) -> None:
    if name not in REJECT_SCORES:
        raise ValueError(f"name must be one of the scores {list(REJECT_SCORES)}, got {name!r}")
