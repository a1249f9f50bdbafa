"""The task-constraint Bayesian network of Madry et al. (2012), Sec. II (Fig. 3).

Structure: learnt from the discretised database by hill climbing (pgmpy ``HillClimbSearch``)
under the BDeu or the BIC score, or drawn by hand (:data:`EXPERT_EDGES`). Parameters: pgmpy's
``DiscreteBayesianEstimator`` with a BDeu prior (equivalent sample size ``ess``), i.e. the
posterior mean of every conditional probability table under a Dirichlet prior that spreads
``ess`` pseudo-counts evenly over each table. Inference: variable elimination, e.g.
``P(obcl | task)``, ``P(pos | obcl, task)``, ``P(pos, dir | task)``.

The chapter's network (:func:`select_network`): the database cases are discretised
(:func:`recoglib.tasknet.discretise.fit_discretiser`), the candidate structures of
:data:`STRUCTURE_METHODS` and :data:`EXPERT_EDGES` are learnt and fitted without the models of
one shape and scored on that shape's cases (mean log-likelihood per case); among the
structures that keep :data:`GRASP_QUESTION_EDGES`, the best held-out one is learnt again and
fitted on all cases.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from pgmpy.causal_discovery import ExpertKnowledge, HillClimbSearch
from pgmpy.models import DiscreteBayesianNetwork
from pgmpy.parameter_estimator import DiscreteBayesianEstimator
from pgmpy.structure_score import BIC, BDeu

from recoglib.tasknet.discretise import fit_discretiser

with warnings.catch_warnings():
    # pgmpy 1.1.2's inference package imports its own deprecated pgmpy.estimators module
    warnings.filterwarnings(
        "ignore", message=r".pgmpy\.estimators\.StructureScore. is deprecated", category=FutureWarning
    )
    from pgmpy.inference import VariableElimination

__all__ = [
    "EXPERT_EDGES",
    "GRASP_QUESTION_EDGES",
    "SELECTED_STRUCTURE",
    "STRUCTURE_METHODS",
    "NetworkChoice",
    "TaskNetwork",
    "fit_network",
    "learn_structure",
    "log_likelihood",
    "select_network",
    "selected_network",
    "structure_score",
]

GRASP_QUESTION_EDGES: tuple[tuple[str, str], ...] = (("task", "pos"), ("obcl", "pos"), ("task", "dir"), ("obcl", "dir"))
"""Edges the grasp questions presuppose: where and from where to grasp depend on the task and
the object. Hill climbing alone may leave them out (a 17-state ``pos`` with two more parents
costs many parameters), which would make ``P(pos | obcl, task)`` blind to the task; structure
learning can be asked to keep them."""

EXPERT_EDGES: tuple[tuple[str, str], ...] = (
    ("task", "obcl"),
    ("task", "pos"),
    ("task", "dir"),
    ("task", "fvol"),
    ("obcl", "size"),
    ("obcl", "pos"),
    ("obcl", "pshcv"),
    ("dir", "fcon"),
    ("dir", "pos"),
    ("pos", "coc"),
    ("size", "fcon"),
    ("pshcv", "fcon"),
)
"""A hand-drawn structure: the task selects the object and where and from where to grasp it;
the object sets its size, its parts and where it can be held; the hand's final configuration
follows from the approach, the object's size and the grasped part; the contacts from the
grasp position."""


def learn_structure(
    data: pd.DataFrame, score: str = "bdeu", max_indegree: int | None = 3, required: Sequence[tuple[str, str]] = ()
) -> tuple[tuple[str, str], ...]:
    """Edges of the structure hill climbing finds on ``data`` under ``score`` (``"bdeu"`` or
    ``"bic"``), keeping the ``required`` edges (pgmpy ``ExpertKnowledge``) if any."""
    methods = {"bdeu": "bdeu", "bic": "bic-d"}
    if score not in methods:
        raise ValueError(f"score must be one of {list(methods)}, got {score!r}")
    unknown = sorted({v for e in required for v in e} - set(data.columns))
    if unknown:
        raise ValueError(f"required edges name unknown variables {unknown}")
    expert = ExpertKnowledge(required_edges=list(required)) if required else None
    hc = HillClimbSearch(
        scoring_method=methods[score],
        max_indegree=max_indegree,
        expert_knowledge=expert,
        return_type="dag",
        show_progress=False,
    ).fit(data)
    return tuple(sorted(hc.causal_graph_.edges()))


def structure_score(edges, data: pd.DataFrame, score: str = "bic") -> float:
    """The BIC or BDeu score of the structure ``edges`` on ``data`` (higher is better)."""
    scorers = {"bic": BIC, "bdeu": BDeu}
    if score not in scorers:
        raise ValueError(f"score must be one of {list(scorers)}, got {score!r}")
    m = DiscreteBayesianNetwork(list(edges))
    m.add_nodes_from(data.columns)
    return float(scorers[score](data).score(m))


@dataclass(frozen=True)
class TaskNetwork:
    """A fitted :class:`pgmpy.models.DiscreteBayesianNetwork` with its variables' state names,
    and variable-elimination queries that check their input."""

    model: DiscreteBayesianNetwork
    state_names: dict

    def _check(self, variables: Sequence[str], evidence: Mapping | None):
        for v in list(variables) + list((evidence or {}).keys()):
            if v not in self.state_names:
                raise ValueError(f"unknown variable {v!r}; the network has {list(self.state_names)}")
        for v, s in (evidence or {}).items():
            if s not in self.state_names[v]:
                raise ValueError(f"evidence {v}={s!r} is not a state of {v!r}; its states are {self.state_names[v]}")
        if set(variables) & set(evidence or {}):
            raise ValueError(
                f"a variable cannot be both queried and observed: {sorted(set(variables) & set(evidence))}"
            )

    def query(self, variables: Sequence[str], evidence: Mapping | None = None) -> np.ndarray:
        """The joint distribution of ``variables`` given ``evidence``, as an array indexed in
        ``variables`` order by the variables' states (in :attr:`state_names` order)."""
        variables = list(variables)
        self._check(variables, evidence)
        f = VariableElimination(self.model).query(
            variables, evidence=dict(evidence or {}), joint=True, show_progress=False
        )
        order = [f.variables.index(v) for v in variables]
        vals = np.transpose(f.values, order)
        # reorder the factor's states to this network's state order
        for ax, v in enumerate(variables):
            idx = [f.state_names[v].index(s) for s in self.state_names[v]]
            vals = np.take(vals, idx, axis=ax)
        return vals

    def distribution(self, variable: str, evidence: Mapping | None = None) -> pd.Series:
        """``P(variable | evidence)`` as a Series indexed by the variable's states."""
        return pd.Series(self.query([variable], evidence), index=pd.Index(self.state_names[variable], name=variable))

    @property
    def edges(self) -> tuple[tuple[str, str], ...]:
        """The network's (parent, child) edges, sorted."""
        return tuple(sorted(self.model.edges()))


def fit_network(edges, data: pd.DataFrame, state_names: Mapping, ess: float = 5.0) -> TaskNetwork:
    """Fit the tables of the structure ``edges`` on ``data`` (BDeu prior, equivalent sample size ``ess``)."""
    if not ess > 0:
        raise ValueError(f"equivalent sample size must be positive, got {float(ess)}")
    unknown = [c for c in data.columns if c not in state_names]
    if unknown:
        raise ValueError(f"no state names for the columns {unknown}")
    for c in data.columns:
        bad = sorted(set(data[c]) - set(state_names[c]), key=str)
        if bad:
            raise ValueError(f"column {c!r} holds values {bad} outside its states {list(state_names[c])}")
    m = DiscreteBayesianNetwork(list(edges))
    m.add_nodes_from(data.columns)
    names = {c: list(state_names[c]) for c in data.columns}
    est = DiscreteBayesianEstimator(state_names=names, prior_type="BDeu", equivalent_sample_size=ess).fit(m, data)
    m.add_cpds(*est.parameters_)
    m.check_model()
    return TaskNetwork(model=m, state_names=names)


def log_likelihood(net: TaskNetwork, data: pd.DataFrame) -> float:
    """Mean log-likelihood (nats per case) of ``data`` under the fitted network:
    the mean over rows of ``sum_i log P(x_i | parents(x_i))``."""
    total = np.zeros(len(data))
    for cpd in net.model.get_cpds():
        vars_ = cpd.variables  # the variable first, then its parents
        idx = []
        for v in vars_:
            pos = {s: k for k, s in enumerate(cpd.state_names[v])}
            try:
                idx.append(data[v].map(pos).to_numpy(dtype=int))
            except (ValueError, TypeError) as exc:
                raise ValueError(f"column {v!r} holds values outside its states") from exc
        total += np.log(cpd.values[tuple(idx)])
    return float(total.mean())


STRUCTURE_METHODS: dict[str, tuple[str, tuple[tuple[str, str], ...]]] = {
    "hill climbing, BDeu": ("bdeu", ()),
    "hill climbing, BIC": ("bic", ()),
    "hill climbing, BDeu, grasp edges kept": ("bdeu", GRASP_QUESTION_EDGES),
    "hill climbing, BIC, grasp edges kept": ("bic", GRASP_QUESTION_EDGES),
}
"""The learnt candidate structures: name -> (score, edges the search must keep)."""

SELECTED_STRUCTURE = "hill climbing, BDeu, grasp edges kept"
"""The structure :func:`select_network` chooses on the grasp database (chapter 9 asserts it), so
that other chapters can learn the same network without rerunning the comparison
(:func:`selected_network`)."""


@dataclass(frozen=True)
class NetworkChoice:
    """The result of :func:`select_network`: the fitted ``disc`` (discretiser) and the
    discretised ``data`` of all cases; per candidate structure its ``structures`` (edges learnt
    without the held-out shape) and a ``comparison`` row (edges, whether it keeps the grasp
    question's links, BIC and BDeu on the training cases, held-out mean log-likelihood per
    case); the ``chosen`` name, its ``edges`` learnt on all cases and the fitted ``net``."""

    disc: object
    data: pd.DataFrame
    structures: dict
    comparison: pd.DataFrame
    chosen: str
    edges: tuple[tuple[str, str], ...]
    net: TaskNetwork


def select_network(cases: pd.DataFrame, seed: int = 0, held_shape: int = 3, ess: float = 5.0) -> NetworkChoice:
    """Discretise the database ``cases`` (k-means seeded with ``seed``), compare the candidate
    structures with the models of shape ``held_shape`` held out (discretiser, structures and
    tables fitted on the other shapes' cases only), and fit the chosen one on all cases (module
    docstring)."""
    if "shape" not in cases.columns or not (cases["shape"] == held_shape).any():
        raise ValueError(f"no cases of the held-out shape {held_shape} in the database")
    held = (cases["shape"] == held_shape).to_numpy()
    # the comparison sees nothing of the held-out shape: its discretiser is fitted on the training
    # cases only, and the held-out cases are discretised with it
    train_disc = fit_discretiser(cases[~held], seed=seed)
    train, test = train_disc.transform(cases[~held]), train_disc.transform(cases[held])
    disc = fit_discretiser(cases, seed=seed)
    data = disc.transform(cases)
    structures = {name: learn_structure(train, sc, required=req) for name, (sc, req) in STRUCTURE_METHODS.items()}
    structures["expert"] = EXPERT_EDGES
    rows = {}
    for name, e in structures.items():
        net_k = fit_network(e, train, train_disc.state_names, ess)
        rows[name] = {
            "edges": len(e),
            "task-pos-dir links": set(GRASP_QUESTION_EDGES) <= set(e),
            "BIC (train)": structure_score(e, train, "bic"),
            "BDeu (train)": structure_score(e, train, "bdeu"),
            "held-out log-lik / case": log_likelihood(net_k, test),
        }
    comparison = pd.DataFrame(rows).T
    comparison["edges"] = comparison["edges"].astype(int)
    comparison["task-pos-dir links"] = comparison["task-pos-dir links"].astype(bool)
    for c in ("BIC (train)", "BDeu (train)", "held-out log-lik / case"):
        comparison[c] = comparison[c].astype(float)
    usable = comparison[comparison["task-pos-dir links"]]
    chosen = str(usable["held-out log-lik / case"].idxmax())
    if chosen == "expert":
        edges = EXPERT_EDGES
    else:
        score, req = STRUCTURE_METHODS[chosen]
        edges = learn_structure(data, score, required=req)
    net = fit_network(edges, data, disc.state_names, ess)
    return NetworkChoice(disc, data, structures, comparison, chosen, edges, net)


def selected_network(cases: pd.DataFrame, seed: int = 0, ess: float = 5.0) -> tuple[TaskNetwork, object]:
    """Chapter 9's network without its comparison: the database ``cases`` discretised (k-means
    seeded with ``seed``), the structure of :data:`SELECTED_STRUCTURE` learnt on all of them and
    its tables fitted, exactly as :func:`select_network` does for its chosen candidate. Returns
    ``(net, discretiser)``."""
    disc = fit_discretiser(cases, seed=seed)
    data = disc.transform(cases)
    score, required = STRUCTURE_METHODS[SELECTED_STRUCTURE]
    edges = learn_structure(data, score, required=required)
    return fit_network(edges, data, disc.state_names, ess), disc
