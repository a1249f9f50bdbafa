"""Every scikit-learn estimator of recoglib passes scikit-learn's estimator checks (``parametrize_with_checks``).

**Found, not listed.** As scikit-learn's own ``test_common`` does (``sklearn.utils.discovery.all_estimators``),
:func:`recoglib_estimators` walks every module of the package and collects the public classes defined there that
subclass ``sklearn.base.BaseEstimator``; each is checked. :data:`ESTIMATOR_CLASSES` names them, and
``test_the_scan_finds_every_estimator`` fails when the scan finds one more (or one less): a new classifier is
checked from the day it is written, and is then added here (with, if it must, its check parameters and expected
failures).

**One place for exceptions.** :data:`CHECK_PARAMS` gives the parameters a class is checked with where its defaults
cannot take the checks' data (each with the reason), or several settings that are different code paths;
:data:`EXPECTED_FAILURES` lists, once, the checks that cannot apply, each with its reason; they run as strict
expected failures, so an excused check that starts to pass fails the test until its excuse is removed.
:data:`BUILT` are the models a chapter builds from scikit-learn's own classes (chapter 5's MLS, NM and ND): checked
too, as configured.

**Small data.** No recoglib estimator renders views in ``fit`` or ``predict``: every one takes feature arrays
(curvedness indices, chain-code histograms, spin images, bag-of-words histograms, evidences, weights), so the
checks' own small arrays are the input and no check is skipped for time (all of them: about 35 s of CPU on one core).
A future estimator that renders would get a small view source through its entry in :data:`CHECK_PARAMS`, never a
skip.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import numpy as np
import pytest
from sklearn.base import BaseEstimator, clone
from sklearn.utils.estimator_checks import parametrize_with_checks

import recoglib
from recoglib.loc import TABLE_8_3_CLASSIFIERS, make_classifier

#: Modules the scan does not import: ``__main__``-style entry points that parse the command line on import.
SKIP_MODULES: tuple[str, ...] = ()


def recoglib_estimators() -> list[type]:
    """The public classes defined in recoglib's modules that subclass ``BaseEstimator``, by module and name."""
    found = {}
    for info in pkgutil.walk_packages(recoglib.__path__, prefix="recoglib."):
        if info.name in SKIP_MODULES or any(part.startswith("_") for part in info.name.split(".")):
            continue
        module = importlib.import_module(info.name)
        for name, cls in inspect.getmembers(module, inspect.isclass):
            if issubclass(cls, BaseEstimator) and cls.__module__ == module.__name__ and not name.startswith("_"):
                found[f"{cls.__module__}.{name}"] = cls
    return [found[k] for k in sorted(found)]


#: The estimators the scan must find (class name -> defining module).
ESTIMATOR_CLASSES = {
    "ChiSquareSVM": "recoglib.cues.classifiers",
    "CueCategoriser": "recoglib.cues.categoriser",
    "EvidenceFusion": "recoglib.cues.classifiers",
    "EvidenceSVM": "recoglib.cues.classifiers",
    "LinearToleranceClassifier": "recoglib.loc.linear",
    "OpenEndedRecogniser": "recoglib.openended.recogniser",
    "ChainCodeClassifier": "recoglib.v4.chain_code",
    "CurvednessClassifier": "recoglib.v4.classifier",
}

#: Class name -> the parameter settings it is checked with (default: one instance with its defaults), and why.
CHECK_PARAMS = {
    # The checks' data are not curvedness indices (they lie outside [0, 1]) and their labels are not
    # box/cylinder/sphere, so the chapter's range check and the box/cylinder rule -- both on by default --
    # would refuse them; everything else is the chapter's classifier.
    "CurvednessClassifier": [{"value_range": None, "box_cylinder_rule": False}],
    # A threshold far beyond any normalised distance: eq. 7 never answers unknown, so the checks see the
    # nearest-category classifier (the reject itself: tests/test_openended_recogniser.py).
    "OpenEndedRecogniser": [{"classification_threshold": 1e9}],
    # The checks' X is one block of non-negative features: one cue's histograms.
    "CueCategoriser": [{"cues": ("one",)}],
    # With and without the reject answer of eq. 8.5 (two code paths of predict).
    "LinearToleranceClassifier": [{}, {"reject": False}],
    # The three kernels of the nonlinear integration.
    "EvidenceSVM": [{}, {"kernel": "chi2"}, {"kernel": "intersection"}],
}

#: Models a chapter builds from scikit-learn's own classes, checked as configured.
BUILT = [make_classifier(name) for name in TABLE_8_3_CLASSIFIERS]

_REJECT_OPTION = (
    "the reject option: predict answers the reject label where no class reaches the threshold, so its "
    "answers are not the argmax of predict_proba and views between classes count as wrong"
)
_NOT_EVIDENCES = (
    "the check's X is not evidences: EvidenceFusion takes, per sample, n_cues evidence vectors over the classes "
    "of y (n_cues x M columns) and refuses any other width with a ValueError, so on data of another width or "
    "number of classes the check cannot run (the same properties on evidences: test_evidence_fusion_on_evidences)"
)
_NEGATIVE = "the check feeds negative X although the estimator's positive_only tag is set; chi-square needs X >= 0"

#: Type name -> {check name: why it cannot apply}.
EXPECTED_FAILURES = {
    "CurvednessClassifier": {
        "check_classifiers_train": _REJECT_OPTION,
        "check_fit1d": "a curvedness index is one number per view: a 1-D X is n views (the chapter's form), "
        "so fitting on 1-D input is accepted, not refused",
    },
    "ChainCodeClassifier": {"check_classifiers_train": _REJECT_OPTION},
    "ChiSquareSVM": {
        "check_class_weight_classifiers": _NEGATIVE,
        "check_decision_proba_consistency": _NEGATIVE,
    },
    "EvidenceFusion": {
        **dict.fromkeys(
            (
                "check_estimators_overwrite_params",
                "check_estimators_fit_returns_self",
                "check_readonly_memmap_input",
                "check_n_features_in_after_fitting",
                "check_estimators_dtypes",
                "check_dtype_object",
                "check_pipeline_consistency",
                "check_estimators_nan_inf",
                "check_estimators_pickle",
                "check_classifiers_classes",
            ),
            _NOT_EVIDENCES,
        ),
        "check_classifiers_train": "eq. 2 learns only the cues' weights (one evidence vector here: nothing to "
        "learn), not a boundary: on the check's blobs, which are not evidences, it is no better than their "
        "largest column",
    },
    "RidgeClassifier": {
        "check_non_transformer_estimators_n_iter": "RidgeClassifier's direct solver reports no iteration count "
        "(n_iter_ is None)"
    },
    "Pipeline": dict.fromkeys(
        ("check_estimators_overwrite_params", "check_dont_overwrite_parameters"),
        "a scikit-learn Pipeline fits the estimators of its steps in place, so their fitted attributes show as "
        "parameters",
    ),
}


def _instances() -> list[BaseEstimator]:
    out = []
    for cls in recoglib_estimators():
        out.extend(cls(**params) for params in CHECK_PARAMS.get(cls.__name__, [{}]))
    return out + [clone(m) for m in BUILT]


def _expected_failures(estimator) -> dict[str, str]:
    return EXPECTED_FAILURES.get(type(estimator).__name__, {})


def test_the_scan_finds_every_estimator():
    found = {cls.__name__: cls.__module__ for cls in recoglib_estimators()}
    assert found == ESTIMATOR_CLASSES, "a recoglib estimator was added or removed: update ESTIMATOR_CLASSES"
    assert len(found) == 8
    built = {type(m).__name__ for m in BUILT}
    stale = (set(CHECK_PARAMS) | set(EXPECTED_FAILURES)) - set(found) - built
    assert not stale, f"entries for estimators that are not checked: {sorted(stale)}"


def test_evidence_fusion_on_evidences():
    """The properties of the checks EvidenceFusion is excused, on the data it takes: evidences."""
    from recoglib.cues.classifiers import EvidenceFusion

    g = np.random.default_rng(0)
    y = np.repeat(np.arange(3), 10)
    good = np.eye(3)[y] * 0.8 + 0.1 + g.uniform(0, 0.05, (30, 3))
    noise = g.dirichlet(np.ones(3), 30)
    X = np.hstack([noise, good])
    est = EvidenceFusion(n_cues=2)
    params = est.get_params()
    assert est.fit(X, y) is est and est.get_params() == params  # fit returns self, parameters untouched
    assert est.n_features_in_ == 6 and list(est.classes_) == [0, 1, 2]
    assert est.weights_[1] > est.weights_[0] and (est.predict(X) == y).mean() > 0.9
    named = EvidenceFusion(n_cues=2).fit(X, np.array(["a", "b", "c"])[y])
    assert (named.predict(X) == np.array(["a", "b", "c"])[est.predict(X)]).all()  # classes, not indices
    assert np.allclose(EvidenceFusion(n_cues=2).fit(X.astype(np.float32), y).predict_proba(X), est.predict_proba(X))
    ro = X.copy()
    ro.setflags(write=False)
    assert (EvidenceFusion(n_cues=2).fit(ro, y).predict(ro) == est.predict(X)).all()  # read-only input
    bad = X.copy()
    bad[0, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        EvidenceFusion(n_cues=2).fit(bad, y)
    with pytest.raises(ValueError, match="NaN"):
        est.predict(bad)
    with pytest.raises(ValueError, match="2 evidence vectors over 3 categories"):
        EvidenceFusion(n_cues=2).fit(X[:, :5], y)


@parametrize_with_checks(_instances(), expected_failed_checks=_expected_failures, xfail_strict=True)
def test_sklearn_estimator_checks(estimator, check):
    check(estimator)
