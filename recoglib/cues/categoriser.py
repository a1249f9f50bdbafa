"""The integrated 2D-3D categoriser as one estimator (chapter 8, Madry et al. 2012, sections III-C
and III-D), with a reject option, for a segmented candidate of a scene (chapter 10).

:class:`CueCategoriser` holds the whole system of chapter 8 for a chosen set of cues: per cue a
:class:`~recoglib.cues.ChiSquareSVM` (one-against-all chi-square SVMs) whose evidences are the
softmax of eq. 1's ``D_j(x) / tau``, and an :class:`~recoglib.cues.EvidenceFusion` that integrates
the cues' evidences by eq. 2 (the chapter's best: the weighted product of opponentSIFT, HoG and
FPFH). ``X`` holds, per sample, the cues' bags of words side by side, each block as long as its
:class:`~recoglib.cues.Vocabulary` encodes.

**Roles of the data.** As in the chapter's protocol, ``fit`` trains the single-cue SVMs on the
``"train"`` rows, chooses each SVM's ``C`` and fits its temperature on the ``"val_single"`` rows,
and searches the weights of eq. 2 on the ``"val_integration"`` rows (``role`` gives one per row;
without it every row plays every role).

**Reject option.** The integrated confidence of a sample is eq. 1's margin taken on the logarithms
of the integrated supports ``S_j`` of eq. 2: ``C(x) = log S_{j*}(x) - max_{j != j*} log S_j(x)``,
the natural logarithm of the ratio of the best support to the runner-up's. Its unit is the nat;
it is >= 0 and unbounded above: a margin, not a probability, so it does not lie in [0, 1], and
``threshold_`` is in the same unit. The normalised supports themselves, each in [0, 1] and
summing to one, are :meth:`CueCategoriser.predict_proba` (``CandidateCategory.support``). For
the product rule ``log S_j`` is, up to a constant, ``sum_i w_i D_ij(x) / tau_i``, so
``C`` is eq. 1 on the weighted sum of the cues' calibrated ``D_j``; on the supports themselves the
margin would saturate at 1 (product supports are nearly one-hot). A sample whose
confidence is below ``threshold_`` is answered :data:`recoglib.evaluation.UNKNOWN`. With
``threshold=None`` the threshold is chosen on the ``"val_integration"`` rows, which may include
views of objects of categories never taught (label :data:`~recoglib.evaluation.UNKNOWN`, used for
nothing else): the threshold that maximises the mean of the share of known views answered
correctly and the share of unknown views rejected (ties: the lowest); without unknown rows it is 0
(nothing is rejected).

:func:`fit_categoriser` builds the system from the chapter's view database
(:func:`recoglib.cues.object_views`): vocabularies on the training objects' views, bags of words
of every view, and the fit above; the fitted categoriser is cached on disk under
``cache_dir("capstone")``, keyed by a hash of the objects' specs, the content of their views
(:func:`recoglib.cues.dataset.descriptor_key`: every view's content key, which holds the object's
mesh arrays and texture bytes, :func:`recoglib.views.object_digest`), the parameters and the source
of the code that makes it. The cache holds no code and no pickle: it keeps what the fit is made from
(each cue's vocabulary centres, the bags of words of every database view, their categories and
roles) in an ``.npz`` read with ``allow_pickle=False``, beside a JSON file of the key, the format
and the SHA-256 of the ``.npz``; a cached categoriser is the deterministic fit of those arrays, so
it predicts bit for bit as the one fitted first. An entry whose JSON or arrays do not check out
(damaged, another key, a digest that does not match) is reported in a warning naming the file and
rebuilt; a ``.pkl`` file left by older versions is never opened (a warning says it is removed).
:meth:`CueCategoriser.categorise` describes a segmented candidate (RGB
image, mask, points) with the cues and categorises it.
"""

from __future__ import annotations

import functools
import hashlib
import io
import json
import warnings
import zipfile
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data

from recoglib.cues.bow import Vocabulary
from recoglib.cues.catalogue import CueObject
from recoglib.cues.classifiers import RULES, ChiSquareSVM, EvidenceFusion, confidence, fit_temperature
from recoglib.cues.dataset import DESCRIPTORS, ViewParams, descriptor_key, object_views
from recoglib.cues.descriptors import DescriptorError, DescriptorParams, dense_sift, fpfh, hog, opponent_sift
from recoglib.cues.encodings import Encodings, encode_database
from recoglib.evaluation import UNKNOWN, reject_label_for
from recoglib.paths import cache_dir, temporary_sibling

__all__ = [
    "CandidateCategory",
    "CategoriserParams",
    "CueCategoriser",
    "candidate_histograms",
    "categoriser_encodings",
    "categoriser_from_encodings",
    "fit_categoriser",
]

#: The roles a training row can play (``CueCategoriser.fit``'s ``role``).
ROLES = ("train", "val_single", "val_integration")
_FUNCS_2D = {"SIFT": dense_sift, "opponentSIFT": opponent_sift, "HoG": hog}


@dataclass(frozen=True)
class CandidateCategory:
    """The categoriser's answer for one candidate.

    - ``label``: the category, or :data:`~recoglib.evaluation.UNKNOWN` when the confidence is below the threshold.
    - ``best``: the category of highest integrated support (whatever the confidence).
    - ``confidence``: the integrated confidence, eq. 1's margin on the natural logarithms of eq. 2's
      supports, ``log(S_best / S_runner-up)`` in nats: >= 0 and unbounded above, not a probability
      (compare it with ``CueCategoriser.threshold_``, in the same unit).
    - ``support``: the integrated support of every taught category (each in [0, 1], summing to one).
    - ``failed_cues``: the cues that could not be computed for the candidate (their histograms are zero).
    """

    label: str
    best: str
    confidence: float
    support: dict[str, float]
    failed_cues: tuple[str, ...] = ()

    @property
    def rejected(self) -> bool:
        """True when the answer is :data:`~recoglib.evaluation.UNKNOWN` (confidence below the threshold)."""
        return self.label == UNKNOWN


def _row_roles(role, y, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Each row's role (``"all"`` for every row when ``role`` is None) and whether its category is
    :data:`~recoglib.evaluation.UNKNOWN`; ValueError for a role not in :data:`ROLES`, a length that
    is not one per row, or an unknown row that is not a ``"val_integration"`` row."""
    roles = np.full(n, "all", dtype=object) if role is None else np.asarray(role, dtype=object)
    if roles.shape != (n,):
        raise ValueError(f"role must name one role per row of X ({n}), got shape {roles.shape}")
    bad = sorted(set(roles.tolist()) - set(ROLES) - ({"all"} if role is None else set()))
    if bad:
        raise ValueError(f"roles must be among {ROLES}, got {bad}")
    unknown = np.array([str(v) == UNKNOWN for v in y])
    if (unknown & (roles != "val_integration") & (roles != "all")).any() or (role is None and unknown.any()):
        raise ValueError(f"{UNKNOWN!r} rows (categories never taught) can only be 'val_integration' rows")
    return roles, unknown


class CueCategoriser(ClassifierMixin, BaseEstimator):
    """Integrated 2D-3D categoriser: single-cue chi-square SVMs (eq. 1's evidences) fused by eq. 2,
    with a reject option (module docstring).

    Parameters
    ----------
    cues : names of the cues whose histograms ``X`` holds side by side, in order.
    vocabularies : ``None`` or one :class:`~recoglib.cues.Vocabulary` per cue; their lengths split
        ``X`` into the cues' blocks and :meth:`categorise` encodes with them. ``None``: ``X``
        splits into ``len(cues)`` blocks of equal length.
    rule : eq. 2's function, ``"sum"``, ``"product"`` or ``"max"``.
    C_grid : the SVMs' ``C`` tried on the single-cue validation rows (most right, then the smaller).
    weight_step : grid step of eq. 2's weight search.
    threshold : the reject threshold on the integrated confidence (nats, >= 0); ``None`` chooses it
        on the integration validation rows.
    descriptors : the descriptors' parameters :meth:`categorise` uses (those of the training views).

    Attributes
    ----------
    classes_ : the taught categories (of the training rows).
    classifiers_ : one :class:`~recoglib.cues.ChiSquareSVM` per cue, fitted on the training rows
        (its ``X_fit_`` is that cue's block of them).
    training_categories_ : the category of each training row, in the order of ``X_fit_``.
    fusion_ : eq. 2's :class:`~recoglib.cues.EvidenceFusion`, fitted on the integration rows.
    threshold_ : the reject threshold (nats).
    """

    def __init__(
        self,
        cues=("opponentSIFT", "HoG", "FPFH"),
        vocabularies=None,
        rule: str = "product",
        C_grid=(1.0, 10.0, 100.0),
        weight_step: float = 0.1,
        threshold: float | None = None,
        descriptors: DescriptorParams | None = None,
    ):
        self.cues = cues
        self.vocabularies = vocabularies
        self.rule = rule
        self.C_grid = C_grid
        self.weight_step = weight_step
        self.threshold = threshold
        self.descriptors = descriptors

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.positive_only = True
        return tags

    # -- blocks of X ---------------------------------------------------------------------------
    def _lengths(self, n_features: int) -> list[int]:
        cues = tuple(self.cues)
        if not cues:
            raise ValueError("cues must name at least one cue, got none")
        if self.vocabularies is not None:
            if len(self.vocabularies) != len(cues):
                raise ValueError(f"need one vocabulary per cue ({len(cues)}), got {len(self.vocabularies)}")
            lengths = [int(v.length) for v in self.vocabularies]
        else:
            if n_features % len(cues):
                raise ValueError(f"X's {n_features} columns do not split into {len(cues)} cues of equal length")
            lengths = [n_features // len(cues)] * len(cues)
        if sum(lengths) != n_features:
            raise ValueError(f"X must have {sum(lengths)} columns (the cues' histograms), got {n_features}")
        return lengths

    def _blocks(self, X) -> list[np.ndarray]:
        return [X[:, a:b] for a, b in self.block_bounds_]

    # -- fit ------------------------------------------------------------------------------------
    def fit(self, X, y, role=None):
        """Fit on histograms ``X`` (n x sum of the cues' lengths) with categories ``y``; ``role``
        (n,) names each row's role (:data:`ROLES`); rows labelled
        :data:`~recoglib.evaluation.UNKNOWN` may only be ``"val_integration"`` rows."""
        X, y = validate_data(self, X, y, dtype=float, ensure_min_samples=2)
        check_classification_targets(y)
        if X.min() < 0:
            raise ValueError(
                f"Negative values in data passed to CueCategoriser: it needs histograms (>= 0), "
                f"got a minimum of {float(X.min())}"
            )
        if self.rule not in RULES:
            raise ValueError(f"rule must be one of {RULES}, got {self.rule!r}")
        if self.threshold is not None and not (np.isfinite(float(self.threshold)) and float(self.threshold) >= 0):
            raise ValueError(
                f"threshold must be a finite number >= 0 (a log-support margin), got {float(self.threshold)}"
            )
        roles, unknown = _row_roles(role, y, len(X))

        def rows(name):
            sel = ((roles == name) | (roles == "all")) & ~unknown
            if not sel.any():
                raise ValueError(f"no {name!r} rows of a taught category")
            return sel

        tr, v1, v2 = rows("train"), rows("val_single"), rows("val_integration")
        self.classes_ = np.unique(y[tr])
        self.training_categories_ = np.asarray(y[tr], dtype=object)
        if len(self.classes_) < 2:
            raise ValueError(f"a classifier needs at least two classes in y, got 1 class: {self.classes_[0]!r}")
        for name, sel in (("val_single", v1), ("val_integration", v2)):
            extra = sorted(set(y[sel].tolist()) - set(self.classes_.tolist()))
            if extra:
                raise ValueError(f"{name} rows have categories with no training rows: {extra}")
        lengths = self._lengths(X.shape[1])
        edges = np.concatenate([[0], np.cumsum(lengths)])
        self.block_bounds_ = [(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:])]
        blocks = self._blocks(X)
        self.classifiers_ = []
        for B in blocks:
            best = None
            for C in self.C_grid:
                clf = ChiSquareSVM(C=float(C), class_weight="balanced").fit(B[tr], y[tr])
                acc = float(np.mean(clf.predict(B[v1]) == y[v1]))
                if best is None or acc > best[0]:
                    best = (acc, clf)
            clf = best[1]
            clf.set_params(temperature=fit_temperature(clf.D(B[v1]), np.searchsorted(clf.classes_, y[v1])))
            self.classifiers_.append(clf)
        E = self._evidences(blocks)
        self.fusion_ = EvidenceFusion(n_cues=len(blocks), rule=self.rule, step=self.weight_step).fit(E[v2], y[v2])
        if self.threshold is not None:
            self.threshold_ = float(self.threshold)
        else:
            val = (roles == "val_integration") | (roles == "all")
            self.threshold_ = self._choose_threshold(E[val], y[val], unknown[val])
        return self

    def fit_threshold(self, X, y) -> CueCategoriser:
        """Choose ``threshold_`` anew on other validation rows ``X`` with categories ``y``
        (:data:`~recoglib.evaluation.UNKNOWN` for views of categories never taught), by the rule of
        the module docstring: e.g. on views taken as the categoriser will be used, in a scene."""
        X = self._check(X)
        y = np.asarray(y, dtype=object)
        if y.shape != (len(X),):
            raise ValueError(f"y must hold one category per row of X ({len(X)}), got shape {y.shape}")
        unknown = np.array([str(v) == UNKNOWN for v in y])
        if unknown.all() or not unknown.any():
            raise ValueError("choosing a threshold needs rows of taught categories and rows labelled UNKNOWN")
        extra = sorted(set(y[~unknown].tolist()) - set(self.classes_.tolist()))
        if extra:
            raise ValueError(f"rows have categories the categoriser was not taught: {extra}")
        self.threshold_ = self._choose_threshold(self._evidences(self._blocks(X)), y, unknown)
        return self

    def _evidences(self, blocks) -> np.ndarray:
        return np.hstack([clf.predict_proba(B) for clf, B in zip(self.classifiers_, blocks)])

    def _log_supports(self, E) -> np.ndarray:
        """Logarithms of eq. 2's supports, up to a per-sample constant (n x M); for the product rule
        computed without the exponential, so that no support underflows to zero."""
        M = len(self.classes_)
        if self.rule == "product":
            logE = np.log(np.maximum(E.reshape(len(E), -1, M), 1e-300))
            return np.einsum("nlm,l->nm", logE, self.fusion_.weights_)
        return np.log(np.maximum(self.fusion_.predict_proba(E), 1e-300))

    def _choose_threshold(self, E, y, unknown) -> float:
        if not unknown.any():
            return 0.0
        L = self._log_supports(E)
        conf = confidence(L)
        right = (self.classes_[L.argmax(1)] == y) & ~unknown
        cands = np.unique(np.concatenate([[0.0], conf, conf + 1e-9]))
        best = None
        for t in cands:
            accept = conf >= t
            score = 0.5 * float(np.mean((right & accept)[~unknown])) + 0.5 * float(np.mean(~accept[unknown]))
            if best is None or score > best[0] + 1e-12:
                best = (score, float(t))
        return best[1]

    # -- predict ----------------------------------------------------------------------------------
    def _check(self, X) -> np.ndarray:
        check_is_fitted(self)
        X = validate_data(self, X, dtype=float, reset=False)
        if X.min(initial=0.0) < 0:
            raise ValueError(
                f"Negative values in data passed to CueCategoriser: it needs histograms (>= 0), "
                f"got a minimum of {float(X.min())}"
            )
        return X

    def cue_evidences(self, X) -> dict[str, np.ndarray]:
        """Each cue's evidences (n x M over ``classes_``): eq. 1's ``softmax(D_j / tau)``."""
        X = self._check(X)
        return {c: clf.predict_proba(B) for c, clf, B in zip(self.cues, self.classifiers_, self._blocks(X))}

    def predict_proba(self, X) -> np.ndarray:
        """Eq. 2's integrated, normalised supports over ``classes_``."""
        X = self._check(X)
        return self.fusion_.predict_proba(self._evidences(self._blocks(X)))

    def confidence(self, X) -> np.ndarray:
        """The integrated confidence: eq. 1's margin on the natural logarithms of eq. 2's supports,
        ``log(S_best / S_runner-up)`` in nats (>= 0, unbounded above; module docstring)."""
        X = self._check(X)
        return confidence(self._log_supports(self._evidences(self._blocks(X))))

    def predict(self, X) -> np.ndarray:
        """The category of highest support, or the reject answer (:data:`~recoglib.evaluation.UNKNOWN`
        for string categories) where the confidence is below ``threshold_``."""
        S = self.predict_proba(X)
        best = self.classes_[S.argmax(1)]
        reject = self.confidence(X) < self.threshold_
        if not reject.any():
            return best
        out = best.astype(object)
        out[reject] = reject_label_for(self.classes_)
        return out

    # -- a segmented candidate -----------------------------------------------------------------
    def histograms(self, rgb, mask, points, viewpoint=None) -> tuple[np.ndarray, tuple[str, ...]]:
        """The candidate's row of ``X`` (1 x n_features) and the cues that could not be computed."""
        check_is_fitted(self)
        if self.vocabularies is None:
            raise ValueError("categorise needs the vocabularies (fit_categoriser sets them)")
        return candidate_histograms(rgb, mask, points, viewpoint, self.cues, self.vocabularies, self.descriptors)

    def categorise(self, rgb, mask, points, viewpoint=None) -> CandidateCategory:
        """Describe a segmented candidate -- RGB image (H x W x 3 uint8), its mask (H x W) and its
        points (N x 3, world; ``viewpoint`` the camera centre) -- and categorise it."""
        x, failed = self.histograms(rgb, mask, points, viewpoint)
        return self.answer(x, failed)

    def answer(self, x, failed_cues: tuple[str, ...] = ()) -> CandidateCategory:
        """The answer for one candidate's row of ``X`` (1 x n_features, :meth:`histograms`):
        eq. 2's supports, eq. 1's confidence and the reject rule; ``failed_cues`` are passed on."""
        x = self._check(x)
        if x.shape[0] != 1:
            raise ValueError(f"x must be one candidate's row (1 x n_features), got shape {x.shape}")
        failed = tuple(str(f) for f in failed_cues)
        S = self.predict_proba(x)[0]
        c = float(self.confidence(x)[0])
        best = str(self.classes_[int(np.argmax(S))])
        return CandidateCategory(
            label=best if c >= self.threshold_ else UNKNOWN,
            best=best,
            confidence=c,
            support={str(k): float(v) for k, v in zip(self.classes_, S)},
            failed_cues=failed,
        )


def candidate_histograms(
    rgb, mask, points, viewpoint, cues, vocabularies, descriptors: DescriptorParams | None = None
) -> tuple[np.ndarray, tuple[str, ...]]:
    """The bags of words of one segmented candidate for ``cues`` (one ``Vocabulary`` each), side by
    side (1 x total length), and the cues that could not be computed (no keypoint in the mask, too
    few points for FPFH: their histograms are zero, as for a failed database view)."""
    descriptors = DescriptorParams() if descriptors is None else descriptors
    parts, failed = [], []
    for cue, vocab in zip(cues, vocabularies):
        if cue not in DESCRIPTORS:
            raise ValueError(f"cue must be one of {DESCRIPTORS}, got {cue!r}")
        try:
            local = fpfh(points, viewpoint, descriptors) if cue == "FPFH" else _FUNCS_2D[cue](rgb, mask, descriptors)
        except DescriptorError:
            local = None
        if local is None or len(local) == 0:
            parts.append(np.zeros(vocab.length))
            failed.append(cue)
        else:
            parts.append(vocab.encode(local))
    return np.concatenate(parts)[None, :], tuple(failed)


@dataclass(frozen=True)
class CategoriserParams:
    """How :func:`fit_categoriser` builds a :class:`CueCategoriser` from the view database.

    - ``cues``: the cues integrated (the chapter's best: opponentSIFT, HoG, FPFH).
    - ``rule``: eq. 2's rule (the chapter's best: ``"product"``).
    - ``words``: vocabulary size per cue, as ``(cue, words)`` pairs (the chapter's sizes).
    - ``pyramid_levels``: spatial-pyramid levels of the 2D cues (FPFH: a plain bag of words).
    - ``vocabulary_sample``: descriptors sampled to fit a vocabulary.
    - ``C_grid``: the SVMs' ``C`` tried on the single-cue validation views.
    - ``weight_step``: grid step of eq. 2's weight search.
    - ``threshold``: a fixed reject threshold, or ``None`` to choose it on the integration validation views.
    - ``views``: how the database views are taken (8 views 45 deg apart per object).
    - ``seed``: seed of the vocabularies' k-means.
    """

    cues: tuple[str, ...] = ("opponentSIFT", "HoG", "FPFH")
    rule: str = "product"
    words: tuple[tuple[str, int], ...] = (("SIFT", 100), ("opponentSIFT", 100), ("HoG", 60), ("FPFH", 50))
    pyramid_levels: int = 2
    vocabulary_sample: int = 20000
    C_grid: tuple[float, ...] = (1.0, 10.0, 100.0)
    weight_step: float = 0.1
    threshold: float | None = None
    views: ViewParams = field(default_factory=lambda: ViewParams(n_views=8))
    seed: int = 0

    def __post_init__(self):
        unknown = sorted(set(self.cues) - set(DESCRIPTORS))
        if not self.cues or unknown:
            raise ValueError(f"cues must be a non-empty subset of {DESCRIPTORS}, got {self.cues!r}")
        if self.rule not in RULES:
            raise ValueError(f"rule must be one of {RULES}, got {self.rule!r}")
        missing = sorted(set(self.cues) - {c for c, _ in self.words})
        if missing:
            raise ValueError(f"words must give a vocabulary size for every cue, missing {missing}")


@functools.lru_cache(maxsize=1)
def _source_digest() -> str:
    """SHA-256 of the code a fitted categoriser depends on (the view database's, the bag of words',
    the classifiers' and this module's)."""
    h = hashlib.sha256()
    root = Path(__file__).resolve().parents[1]
    names = ("categoriser.py", "classifiers.py", "kernels.py", "bow.py", "descriptors.py", "dataset.py")
    for path in [root / "tabletop.py"] + [root / "cues" / n for n in names]:
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _roles(train, val_single, val_integration, unknown) -> tuple[dict, list]:
    """The objects per role (``train``, ``val_single``, ``val_integration``) and the unknown ones,
    checked: every role holds an object, the unknown objects are of categories never taught and
    an object plays one role only."""
    groups = {"train": list(train), "val_single": list(val_single), "val_integration": list(val_integration)}
    for name, objs in groups.items():
        if not objs:
            raise ValueError(f"{name} needs at least one object, got none")
    taught = {o.category for o in groups["train"]}
    clash = sorted({o.name for o in unknown if o.category in taught})
    if clash:
        raise ValueError(f"unknown objects must be of categories never taught, got {clash}")
    names = [o.name for objs in (*groups.values(), unknown) for o in objs]
    if len(set(names)) != len(names):
        raise ValueError("an object may play only one role (train, validation, unknown)")
    return groups, list(unknown)


def fit_categoriser(
    train: list[CueObject],
    val_single: list[CueObject],
    val_integration: list[CueObject],
    unknown: list[CueObject] = (),
    params: CategoriserParams = CategoriserParams(),
    extra_train: tuple | None = None,
) -> CueCategoriser:
    """A :class:`CueCategoriser` fitted on the view database of the objects given per role
    (``unknown``: objects of categories never taught, with the integration validation views, to
    choose the reject threshold). Every category of ``val_single`` and ``val_integration`` must have
    training objects. ``extra_train``: ``(X, y)``, more training rows (bags of words with these
    vocabularies, :meth:`CueCategoriser.histograms`, and their taught categories) beside the
    training views. Cached on disk (module docstring)."""
    groups, unknown = _roles(train, val_single, val_integration, unknown)
    payload = {
        "objects": {r: [o.spec.to_dict() | {"name": o.name} for o in objs] for r, objs in groups.items()},
        "unknown": [o.spec.to_dict() | {"name": o.name} for o in unknown],
        "categories": [[o.name, o.category] for objs in (*groups.values(), unknown) for o in objs],
        "params": asdict(params),
        "src": _source_digest(),
        # what the views are made of: an edited generator, texture or PNG encoder is another key
        "views": {o.name: descriptor_key(o, params.views) for objs in (*groups.values(), unknown) for o in objs},
    }
    key = hashlib.sha256(json.dumps(payload, sort_keys=True, default=str).encode()).hexdigest()[:20]
    stem = cache_dir("capstone") / f"categoriser-{key}"
    encodings = _load_encodings(stem, key, params)
    if encodings is None:
        encodings = _fit_rows(_database_encodings(groups, unknown, params), groups, unknown, params)
        _save_encodings(stem, key, encodings)
    return _build(params, _with_extra(encodings, extra_train))


def categoriser_encodings(
    train: list[CueObject],
    val_single: list[CueObject],
    val_integration: list[CueObject],
    unknown: list[CueObject] = (),
    params: CategoriserParams = CategoriserParams(),
) -> Encodings:
    """The first stage of :func:`fit_categoriser` as data (:class:`recoglib.cues.Encodings`, the form
    chapter 8 stores, repetition 0): one vocabulary per cue of ``params``, fitted on the training
    objects' views, and the word counts and failure codes of every view of every object given.
    :func:`categoriser_from_encodings` fits on them the categoriser :func:`fit_categoriser` fits,
    bit for bit."""
    groups, unknown = _roles(train, val_single, val_integration, unknown)
    return _database_encodings(groups, unknown, params)


def categoriser_from_encodings(
    encodings: Encodings,
    train: list[CueObject],
    val_single: list[CueObject],
    val_integration: list[CueObject],
    unknown: list[CueObject] = (),
    params: CategoriserParams = CategoriserParams(),
    extra_train: tuple | None = None,
) -> CueCategoriser:
    """The :class:`CueCategoriser` of :func:`fit_categoriser` fitted on ``encodings``
    (:func:`categoriser_encodings`, or :func:`recoglib.cues.encodings_from_tables` of its stored
    tables) instead of the rendered views: the bags of words are the pyramid histograms of the
    stored word counts (eq. of :func:`~recoglib.cues.bow.pyramid_histogram`), the same floats as
    the live encoding's. ``ValueError`` if a cue of ``params`` has no vocabulary or a view of an
    object given has no counts. ``extra_train``: as for :func:`fit_categoriser`."""
    groups, unknown = _roles(train, val_single, val_integration, unknown)
    missing = [c for c in params.cues if c not in encodings.vocabularies]
    if missing:
        raise ValueError(f"encodings has no vocabulary of the cues {missing}")
    return _build(params, _with_extra(_fit_rows(encodings, groups, unknown, params), extra_train))


def _with_extra(enc: _Encodings, extra_train) -> _Encodings:
    """``enc`` with the rows of ``extra_train`` (``(X, y)`` or None) added as training rows."""
    if extra_train is None:
        return enc
    X, y = extra_train
    X = np.asarray(X, dtype=np.float64)
    y = np.asarray(y, dtype=object)
    if X.ndim != 2 or X.shape[1] != enc.X.shape[1] or len(y) != len(X):
        raise ValueError(
            f"extra_train must be (X, y) with X of {enc.X.shape[1]} columns and one category per row, "
            f"got shapes {X.shape} and {y.shape}"
        )
    unknown_cats = sorted(set(map(str, y)) - set(map(str, enc.y[enc.role == "train"])))
    if unknown_cats:
        raise ValueError(f"extra_train holds categories with no training views: {unknown_cats}")
    if not np.all(np.isfinite(X)) or X.min(initial=0.0) < 0:
        raise ValueError("extra_train's X must be finite histograms (>= 0)")
    return _Encodings(
        enc.vocabularies,
        np.vstack([enc.X, X]),
        np.concatenate([enc.y, y]),
        np.concatenate([enc.role, np.full(len(y), "train", dtype=object)]),
    )


#: Version of the cached categoriser's files (``categoriser-<key>.npz`` and ``.json``).
_CACHE_FORMAT = 1


@dataclass(frozen=True)
class _Encodings:
    """What a fitted categoriser is made from: one vocabulary per cue, the bags of words ``X`` of
    the database views, their categories ``y`` and roles."""

    vocabularies: tuple[Vocabulary, ...]
    X: np.ndarray
    y: np.ndarray
    role: np.ndarray


def _cache_files(stem: Path) -> tuple[Path, Path]:
    return stem.with_name(stem.name + ".npz"), stem.with_name(stem.name + ".json")


def _save_encodings(stem: Path, key: str, enc: _Encodings) -> None:
    """Write the ``.npz`` of the encodings, then the JSON naming its digest (both atomically)."""
    npz, meta = _cache_files(stem)
    arrays = {"X": enc.X, "y": enc.y.astype(str), "role": enc.role.astype(str)}
    arrays |= {f"centres_{i}": v.centres for i, v in enumerate(enc.vocabularies)}
    buffer = io.BytesIO()  # an npz with fixed time stamps: the same arrays give the same bytes in any process
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_STORED) as zf:
        for name, arr in arrays.items():
            with zf.open(zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0)), "w") as f:
                np.lib.format.write_array(f, np.asarray(arr), allow_pickle=False)
    data = buffer.getvalue()
    info = {
        "format": _CACHE_FORMAT,
        "key": key,
        "levels": [int(v.levels) for v in enc.vocabularies],
        "npz_sha256": hashlib.sha256(data).hexdigest(),
    }
    for path, blob in ((npz, data), (meta, json.dumps(info, sort_keys=True).encode())):
        tmp = temporary_sibling(path)
        tmp.write_bytes(blob)
        tmp.replace(path)


def _load_encodings(stem: Path, key: str, params: CategoriserParams) -> _Encodings | None:
    """The cached encodings of ``stem``, or ``None`` (with a warning naming the file if a file was
    there but did not check out). Never unpickles anything."""
    npz, meta = _cache_files(stem)
    legacy = stem.with_name(stem.name + ".pkl")
    if legacy.exists():
        warnings.warn(
            f"ignoring {legacy}: categorisers are no longer cached as pickles, which are never loaded; removing it",
            RuntimeWarning,
            stacklevel=3,
        )
        legacy.unlink(missing_ok=True)
    if not npz.exists() and not meta.exists():
        return None
    try:
        return _read_encodings(npz, meta, key, params)
    except (OSError, EOFError, ValueError, KeyError, TypeError, zipfile.BadZipFile) as exc:
        warnings.warn(
            f"cached categoriser {npz} is damaged or not this one ({exc}); rebuilding it", RuntimeWarning, stacklevel=3
        )
        return None


def _read_encodings(npz: Path, meta: Path, key: str, params: CategoriserParams) -> _Encodings:
    info = json.loads(meta.read_text(encoding="utf-8"))
    if not isinstance(info, dict) or info.get("format") != _CACHE_FORMAT or info.get("key") != key:
        raise ValueError(f"{meta.name} is not format {_CACHE_FORMAT} of key {key}")
    data = npz.read_bytes()
    if hashlib.sha256(data).hexdigest() != info.get("npz_sha256"):
        raise ValueError(f"the SHA-256 of {npz.name} does not match {meta.name}")
    levels = info.get("levels")
    if not isinstance(levels, list) or len(levels) != len(params.cues) or not all(type(v) is int for v in levels):
        raise ValueError(f"{meta.name} must give one pyramid level count per cue ({len(params.cues)})")
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        X, y, role = z["X"], z["y"], z["role"]
        centres = [z[f"centres_{i}"] for i in range(len(params.cues))]
    if X.dtype != np.float64 or X.ndim != 2 or y.dtype.kind != "U" or role.dtype.kind != "U":
        raise ValueError("X must be float64 rows and y, role strings")
    if y.shape != (len(X),) or role.shape != (len(X),):
        raise ValueError(f"y and role must have one entry per row of X ({len(X)})")
    if any(c.dtype != np.float32 or c.ndim != 2 for c in centres):
        raise ValueError("vocabulary centres must be float32 matrices")
    vocabs = tuple(Vocabulary(c, lev) for c, lev in zip(centres, levels))
    if sum(v.length for v in vocabs) != X.shape[1]:
        raise ValueError(f"the vocabularies encode {sum(v.length for v in vocabs)} columns, X has {X.shape[1]}")
    return _Encodings(vocabs, X, y.astype(object), role.astype(object))


def _database_encodings(groups: dict, unknown: list, params: CategoriserParams) -> Encodings:
    """The vocabularies fitted on the training views and every view's word counts and failure
    codes (:class:`recoglib.cues.Encodings`, repetition 0)."""
    db = {o.name: object_views(o, params.views) for objs in (*groups.values(), unknown) for o in objs}
    words = dict(params.words)
    vocabs = {}
    for i, cue in enumerate(params.cues):
        descs = [
            d for o in groups["train"] for d, f in zip(db[o.name].descriptors[cue], db[o.name].failures[cue]) if f == ""
        ]
        levels = 1 if cue == "FPFH" else params.pyramid_levels
        vocabs[cue] = Vocabulary.fit(
            descs, words[cue], levels, params.vocabulary_sample, seed=np.random.SeedSequence([params.seed, i])
        )
    return encode_database(db, vocabs, 0)


def _fit_rows(enc: Encodings, groups: dict, unknown: list, params: CategoriserParams) -> _Encodings:
    """The rows the categoriser is fitted on: every view's bags of words (``enc``'s histograms), with
    its category (:data:`~recoglib.evaluation.UNKNOWN` for the unknown objects) and role."""
    X, y, role = [], [], []
    members = [(r, o) for r, objs in groups.items() for o in objs] + [("unknown", o) for o in unknown]
    for r, o in members:
        fails = {c: enc.failures[c] for c in params.cues}
        views = sorted(k for name, k in fails[params.cues[0]] if name == o.name)
        if not views:
            raise ValueError(f"encodings holds no view of {o.name!r}")
        samples = [(o.name, k) for k in views]
        H = np.hstack([enc.histograms(c, samples) for c in params.cues])
        if r == "train":  # a view with a failed cue is left out of training
            H = H[[all(fails[c][x] == "" for c in params.cues) for x in samples]]
        X.append(H)
        y += [UNKNOWN if r == "unknown" else o.category] * len(H)
        role += ["val_integration" if r == "unknown" else r] * len(H)
    vocabs = tuple(enc.vocabularies[c] for c in params.cues)
    return _Encodings(vocabs, np.vstack(X).astype(np.float64), np.array(y, dtype=object), np.array(role, dtype=object))


def _build(params: CategoriserParams, enc: _Encodings) -> CueCategoriser:
    """The categoriser fitted on ``enc`` (deterministic: the same arrays give the same model)."""
    model = CueCategoriser(
        cues=tuple(params.cues),
        vocabularies=enc.vocabularies,
        rule=params.rule,
        C_grid=tuple(params.C_grid),
        weight_step=params.weight_step,
        threshold=params.threshold,
        descriptors=params.views.descriptors,
    )
    return model.fit(enc.X, enc.y, role=enc.role)
