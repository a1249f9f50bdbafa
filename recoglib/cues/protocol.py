"""The experimental protocol of Madry et al. (2012, section IV-B) and one repetition of it.

**Split.** Per category the 10 objects are drawn at random (seeded per repetition) into 4 for
training, 1 to validate the single-cue classifiers, 1 to validate the integration and 4 for the
test: a test object is never a training object.

**Views.** Training uses 8 views 45 deg apart (the even views ``0, 2, ..., 14`` of the 16); each
test object is seen in 8 views of which ``N`` (0 to 8) are *unknown*, i.e. from the odd views
between the training viewpoints, and ``8 - N`` from the even ones (*Setup-N*; the paper's
*Setup-50* is ``N = 4``), the views drawn at random from a seed of (repetition, N, object). The
validation objects are seen as in Setup-50. Every view is one sample (views are not fused).

**Single cues.** Per descriptor a vocabulary (k-means on the training views), the (pyramid) bag
of words of every view, a :class:`~recoglib.cues.ChiSquareSVM` whose ``C`` is chosen on the
single-cue validation set (most right, then the smaller ``C``), and the evidences' temperature
fitted on the same set. A view whose descriptor could not be computed gets an all-zero histogram
(and is left out of training).

**Integration.** For every pair, triple and the quadruple of cues: eq. 2 with the sum, product and
max rules, weights searched on the integration validation set; and an :class:`EvidenceSVM` with
each nonlinear kernel trained on that set's evidences.

:func:`run_repetition` returns the categorisation rate of every method and setup as rows, plus
the Setup-50 predictions of the single cues and the integrations (for the confusion matrices).
It runs in two stages: :func:`encode_repetition` (the vocabularies and every view's word counts,
from the database's local descriptors) and :func:`classify_repetition` (everything after, from
those encodings alone), so that a repetition's encodings can be stored and its second stage
rerun without the database (:mod:`recoglib.cues.encodings`).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from recoglib import rng
from recoglib.cues.bow import Vocabulary
from recoglib.cues.catalogue import CUE_CATEGORIES, CueObject
from recoglib.cues.classifiers import (
    NONLINEAR_KERNELS,
    RULES,
    ChiSquareSVM,
    EvidenceFusion,
    EvidenceSVM,
    fit_temperature,
)
from recoglib.cues.dataset import DESCRIPTORS, ObjectViews
from recoglib.cues.encodings import Encodings, encode_database
from recoglib.evaluation import accuracy

__all__ = [
    "ProtocolParams",
    "Split",
    "classify_repetition",
    "combinations",
    "encode_repetition",
    "method_name",
    "run_repetition",
    "setup_views",
    "split_objects",
]


@dataclass(frozen=True)
class ProtocolParams:
    """Parameters of the protocol.

    split : objects per category for training, single-cue validation, integration validation, test.
    n_views : views per object in the database; training uses the even ones.
    n_test_views : test views per object.
    setups : numbers of unknown test views evaluated (Setup-N).
    words : vocabulary size per descriptor.
    pyramid_levels : spatial-pyramid levels of the 2D descriptors (FPFH: a plain bag of words).
    vocabulary_sample : descriptors sampled to fit a vocabulary.
    C_grid : values of the SVM's ``C`` tried on the single-cue validation set.
    weight_step : grid step of the weight search of eq. 2.
    nonlinear_C : ``C`` of the integrating SVM.
    seed : seed of the repetitions (repetition ``r`` draws from ``SeedSequence([seed, r])``).
    """

    split: tuple[int, int, int, int] = (4, 1, 1, 4)
    n_views: int = 16
    n_test_views: int = 8
    setups: tuple[int, ...] = tuple(range(9))
    words: dict = field(
        default_factory=lambda: {
            "SIFT": 100,
            "opponentSIFT": 100,
            "HoG": 60,
            "FPFH": 50,
        }
    )
    pyramid_levels: int = 2
    vocabulary_sample: int = 20000
    C_grid: tuple[float, ...] = (1.0, 10.0, 100.0)
    weight_step: float = 0.1
    nonlinear_C: float = 10.0
    seed: int = 0

    def __hash__(self):
        return hash(
            (
                self.split,
                self.n_views,
                self.n_test_views,
                self.setups,
                tuple(sorted(self.words.items())),
                self.pyramid_levels,
                self.vocabulary_sample,
                self.C_grid,
                self.weight_step,
                self.nonlinear_C,
                self.seed,
            )
        )


@dataclass(frozen=True)
class Split:
    """Object names per role."""

    train: tuple[str, ...]
    val_single: tuple[str, ...]
    val_integration: tuple[str, ...]
    test: tuple[str, ...]


def _seed(*words: int) -> np.random.SeedSequence:
    return np.random.SeedSequence([int(w) for w in words])


def split_objects(objects: list[CueObject], repetition: int, params: ProtocolParams = ProtocolParams()) -> Split:
    """The 4:1:1:4 split of repetition ``repetition`` (per category, seeded)."""
    g = rng(_seed(params.seed, repetition, 1))
    roles: list[list[str]] = [[], [], [], []]
    cats = [c for c in CUE_CATEGORIES if any(o.category == c for o in objects)]
    for c in cats:
        members = sorted((o for o in objects if o.category == c), key=lambda o: o.instance)
        if len(members) != sum(params.split):
            raise ValueError(f"category {c!r} has {len(members)} objects; the split needs {sum(params.split)}")
        order = g.permutation(len(members))
        bounds = np.cumsum((0,) + params.split)
        for r in range(4):
            roles[r] += [members[i].name for i in order[bounds[r] : bounds[r + 1]]]
    return Split(*(tuple(r) for r in roles))


def setup_views(
    n_unknown: int,
    repetition: int,
    object_index: int,
    params: ProtocolParams = ProtocolParams(),
) -> list[int]:
    """The test views of Setup-``n_unknown`` for one object: ``n_unknown`` odd (unseen) views and
    ``8 - n_unknown`` even (training) viewpoints, drawn from a seed of (repetition, N, object)."""
    if not 0 <= n_unknown <= params.n_test_views:
        raise ValueError(f"the number of unknown views must be in [0, {params.n_test_views}], got {n_unknown}")
    g = rng(_seed(params.seed, repetition, 2, n_unknown, object_index))
    seen = np.arange(0, params.n_views, 2)
    unseen = np.arange(1, params.n_views, 2)
    views = list(g.choice(unseen, n_unknown, replace=False)) + list(
        g.choice(seen, params.n_test_views - n_unknown, replace=False)
    )
    return sorted(int(v) for v in views)


def combinations() -> list[tuple[str, ...]]:
    """Every pair, triple and the quadruple of the four cues."""
    return [c for k in (2, 3, 4) for c in itertools.combinations(DESCRIPTORS, k)]


def method_name(cues: tuple[str, ...], how: str) -> str:
    """``"sum: opponentSIFT+HoG+FPFH"`` for an integration, the descriptor name for a single cue."""
    return "+".join(cues) if how == "single" else f"{how}: {'+'.join(cues)}"


def _sets(objects: list[CueObject], repetition: int, params: ProtocolParams):
    """The split, the ``(object, view)`` samples of every set, and the distinct test samples."""
    split = split_objects(objects, repetition, params)
    index = {o.name: i for i, o in enumerate(sorted(objects, key=lambda o: o.name))}
    train_views = list(range(0, params.n_views, 2))
    half = params.n_test_views // 2

    def samples(names, setup):
        return [
            (n, k)
            for n in names
            for k in (setup_views(setup, repetition, index[n], params) if setup is not None else train_views)
        ]

    sets = {
        "train": samples(split.train, None),
        "val_single": samples(split.val_single, half),
        "val_integration": samples(split.val_integration, half),
    }
    for s in params.setups:
        sets[f"test{s}"] = samples(split.test, s)
    test_samples = sorted({x for s in params.setups for x in sets[f"test{s}"]})
    return split, sets, test_samples


def encode_repetition(
    database: dict[str, ObjectViews], repetition: int, params: ProtocolParams = ProtocolParams()
) -> Encodings:
    """The first stage of one repetition (:mod:`recoglib.cues.encodings`): per descriptor a
    vocabulary fitted on the training objects' training views (a seeded sample of their local
    descriptors), and the word counts of every view of every object in ``database``."""
    objects = [v.obj for v in database.values()]
    _, sets, _ = _sets(objects, repetition, params)
    vocabularies = {}
    for d_i, desc in enumerate(DESCRIPTORS):
        levels = 1 if desc == "FPFH" else params.pyramid_levels
        train_desc = [database[n].view(desc, k) for n, k in sets["train"] if database[n].failures[desc][k] == ""]
        vocabularies[desc] = Vocabulary.fit(
            train_desc,
            params.words[desc],
            levels,
            params.vocabulary_sample,
            seed=_seed(params.seed, repetition, 3, d_i),
        )
    return encode_database(database, vocabularies, repetition)


def classify_repetition(enc: Encodings, params: ProtocolParams = ProtocolParams(), keep_models: bool = False):
    """The second stage of one repetition, from its :class:`~recoglib.cues.Encodings`: the
    single-cue SVMs (``C`` and temperature chosen on the single-cue validation set), every
    integration (fitted on the integration validation set) and the rate of every method at every
    setup. Returns what :func:`run_repetition` returns."""
    repetition = enc.repetition
    objects = list(enc.objects)
    split, sets, test_samples = _sets(objects, repetition, params)
    cat_of = {o.name: o.category for o in objects}
    half = params.n_test_views // 2
    # every distinct test sample is encoded once
    pos = {x: i for i, x in enumerate(test_samples)}
    y = {name: np.array([cat_of[n] for n, _ in xs]) for name, xs in sets.items()}
    y["test"] = np.array([cat_of[n] for n, _ in test_samples])

    evid: dict[str, dict[str, np.ndarray]] = {"val_integration": {}, "test": {}}
    rows, preds = [], []
    classifiers = {}
    for desc in DESCRIPTORS:
        ok = np.array([enc.failures[desc][x] == "" for x in sets["train"]])
        X_train, y_train = enc.histograms(desc, sets["train"])[ok], y["train"][ok]
        X_v1, X_v2, X_test = (
            enc.histograms(desc, sets["val_single"]),
            enc.histograms(desc, sets["val_integration"]),
            enc.histograms(desc, test_samples),
        )
        best = None
        for C in params.C_grid:
            clf = ChiSquareSVM(C=C, class_weight="balanced").fit(X_train, y_train)
            acc = float(np.mean(clf.predict(X_v1) == y["val_single"]))
            if best is None or acc > best[0]:
                best = (acc, C, clf)
        clf = best[2]
        idx = np.searchsorted(clf.classes_, y["val_single"])
        clf.set_params(temperature=fit_temperature(clf.D(X_v1), idx))
        classifiers[desc] = clf
        evid["val_integration"][desc] = clf.predict_proba(X_v2)
        evid["test"][desc] = clf.predict_proba(X_test)
        classes = clf.classes_
    # the integrations are fitted once, on the integration validation set
    fitted = {}
    for cues in combinations():
        E2 = np.hstack([evid["val_integration"][c] for c in cues])
        for rule in RULES:
            fitted[(cues, rule)] = (
                "linear",
                EvidenceFusion(n_cues=len(cues), rule=rule, step=params.weight_step).fit(E2, y["val_integration"]),
            )
        for kernel in NONLINEAR_KERNELS:
            fitted[(cues, kernel)] = (
                "nonlinear",
                EvidenceSVM(kernel=kernel, C=params.nonlinear_C).fit(E2, y["val_integration"]),
            )
    for s in params.setups:
        sel = np.array([pos[x] for x in sets[f"test{s}"]])
        truth = y["test"][sel]
        results = []
        for desc in DESCRIPTORS:
            results.append(
                (
                    (desc,),
                    "",
                    "single",
                    classes[np.argmax(evid["test"][desc][sel], axis=1)],
                    None,
                )
            )
        for (cues, how), (kind, model) in fitted.items():
            pred = model.predict(np.hstack([evid["test"][c][sel] for c in cues]))
            results.append((cues, how, kind, pred, getattr(model, "weights_", None)))
        for cues, how, kind, pred, weights in results:
            name = method_name(cues, how if kind != "single" else "single")
            rows.append(_row(repetition, s, name, kind, cues, how, pred, truth, weights))
            if s == half:
                preds += _preds(repetition, name, truth, pred)
    if keep_models:
        models = {
            "vocabularies": dict(enc.vocabularies),
            "classifiers": classifiers,
            "integrations": {k: m for k, (_, m) in fitted.items()},
            "split": split,
        }
        return rows, preds, models
    return rows, preds


def run_repetition(
    database: dict[str, ObjectViews],
    repetition: int,
    params: ProtocolParams = ProtocolParams(),
    keep_models: bool = False,
):
    """One repetition of the protocol: ``(rows, predictions)``, by :func:`encode_repetition` and
    :func:`classify_repetition`.

    ``rows``: dicts with ``repetition, setup (N), method, kind (single/linear/nonlinear), cues,
    rule, rate, n_test, weights``. ``predictions``: dicts with ``repetition, method, true,
    predicted`` for every Setup-50 test view (single cues and integrations). With ``keep_models``
    a third item holds the trained system: ``{"vocabularies": {descriptor: Vocabulary},
    "classifiers": {descriptor: ChiSquareSVM}, "integrations": {(cues, rule or kernel): model},
    "split": Split}``.
    """
    return classify_repetition(encode_repetition(database, repetition, params), params, keep_models)


def _row(rep, setup, method, kind, cues, rule, pred, truth, weights) -> dict:
    return {
        "repetition": rep,
        "setup": setup,
        "method": method,
        "kind": kind,
        "cues": "+".join(cues),
        "rule": rule,
        "rate": round(accuracy(truth, pred), 4),
        "n_test": len(truth),
        "weights": "" if weights is None else " ".join(f"{w:.1f}" for w in weights),
    }


def _preds(rep, method, truth, pred) -> list[dict]:
    return [{"repetition": rep, "method": method, "true": t, "predicted": p} for t, p in zip(truth, pred)]
