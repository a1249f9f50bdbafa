"""Single-cue classifiers and cue integration (chapter 8, Madry et al. 2012, sections III-C, III-D).

:class:`ChiSquareSVM` -- one single-cue object categorisation system (OCS): one-against-all SVMs
(scikit-learn ``SVC`` on a precomputed exponential chi-square kernel), one per category ``j``,
with decision value ``f_j(x)``. Eq. 1's ingredients, following the paper's definition:

- the distance of ``x`` to hyperplane ``j`` is the geometric, signed distance
  ``d_j(x) = f_j(x) / ||w_j||`` (positive on the side of category ``j``), ``||w_j||^2 = a^T K a``
  with ``a`` the signed dual coefficients and ``K`` the kernel among the support vectors;
- ``D_j(x)`` is the difference between that distance and the average distance of the training
  samples to the hyperplane, ``D_j(x) = d_j(x) - mean_i d_j(x_i)``. The paper names the two
  terms of the difference; we take it in the order that makes ``D_j`` grow as ``x`` moves to the
  category's side (the other order would make the strongest category the least likely one);
- eq. 1: the confidence ``C(x) = D_{j*}(x) - max_{j != j*} D_j(x)``, ``j* = argmax_j D_j(x)``.

*Evidences.* For integration every OCS gives a vector of evidences ``d_ij`` over the ``M``
categories that sums to one (eq. 2 requires it): the softmax ``d_ij = exp(D_j(x)/tau) /
sum_k exp(D_k(x)/tau)`` with a temperature ``tau`` (``predict_proba``), chosen on the
single-cue validation set (:func:`fit_temperature`).

:class:`EvidenceFusion` -- linear integration, eq. 2: the support of category ``j`` is
``F(d_1j, ..., d_Lj; w)``, weighted sum ``sum_i w_i d_ij``, weighted product
``prod_i d_ij^{w_i}`` or weighted max ``max_i w_i d_ij``, normalised over the categories; the
weights (summing to one) are found by exhaustive search on a grid of the simplex, on the
integration validation set.

:class:`EvidenceSVM` -- nonlinear integration: an SVM on the concatenated evidences with an RBF,
chi-square or histogram intersection kernel (scikit-learn's one-vs-one ``SVC``: a deviation
from the paper's one-against-all classifiers, see the class).
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.optimize import minimize_scalar
from scipy.special import log_softmax, softmax
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.svm import SVC
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data

from recoglib.cues.kernels import chi_square_distance, chi_square_kernel, histogram_intersection_kernel

__all__ = [
    "NONLINEAR_KERNELS",
    "RULES",
    "ChiSquareSVM",
    "EvidenceFusion",
    "EvidenceSVM",
    "confidence",
    "fit_temperature",
    "hyperplane_norm",
    "simplex_grid",
]

#: The linear integration rules of eq. 2.
RULES = ("sum", "product", "max")
#: The kernels of the nonlinear integration.
NONLINEAR_KERNELS = ("rbf", "chi2", "intersection")


def _non_negative(X, who: str) -> None:
    if X.size and float(X.min()) < 0:
        raise ValueError(
            f"Negative values in data passed to {who}: it needs histograms or evidences (>= 0), "
            f"got a minimum of {float(X.min())}"
        )


def confidence(D) -> np.ndarray:
    """Eq. 1: ``C(x) = D_{j*}(x) - max_{j != j*} D_j(x)`` for each row of ``D`` (n x M, M >= 2)."""
    A = np.asarray(D, dtype=float)
    if A.ndim != 2 or A.shape[1] < 2:
        raise ValueError(f"eq. 1 needs the D_j of at least two categories per sample (n x M), got shape {A.shape}")
    top2 = np.sort(A, axis=1)[:, -2:]
    return top2[:, 1] - top2[:, 0]


def fit_temperature(D, y_index) -> float:
    """The temperature ``tau`` of the evidences ``softmax(D / tau)`` that maximises the likelihood
    of the true categories ``y_index`` (column indices into ``D``), searched on log(tau) in [-6, 4]."""
    A = np.asarray(D, dtype=float)
    idx = np.asarray(y_index, dtype=int)
    if A.ndim != 2 or idx.shape != (A.shape[0],) or A.shape[0] == 0:
        raise ValueError(f"D must be n x M with one category index per row, got {A.shape} and {idx.shape}")

    def nll(log_tau):
        return -float(np.mean(log_softmax(A / np.exp(log_tau), axis=1)[np.arange(len(idx)), idx]))

    res = minimize_scalar(nll, bounds=(-6.0, 4.0), method="bounded", options={"xatol": 1e-4})
    return float(np.exp(res.x))


def hyperplane_norm(svm: SVC, K: np.ndarray) -> float:
    """``||w||`` of a fitted binary ``SVC`` with a precomputed kernel: ``sqrt(a^T K_sv a)``, ``a`` its
    signed dual coefficients and ``K_sv`` the training kernel ``K`` among its support vectors."""
    sv = svm.support_
    a = svm.dual_coef_.ravel()
    return float(np.sqrt(max(float(a @ K[np.ix_(sv, sv)] @ a), 1e-300)))


class ChiSquareSVM(ClassifierMixin, BaseEstimator):
    """One-against-all SVMs with an exponential chi-square kernel and the confidence of eq. 1.

    Parameters
    ----------
    C : SVM regularisation.
    gamma : chi-square kernel width; ``None`` takes ``1 / mean chi-square distance`` of the
        training histograms.
    temperature : ``tau`` of the evidences ``softmax(D / tau)`` (``predict_proba``).
    class_weight : passed to each binary ``SVC`` (``"balanced"`` offsets the 1-against-(M-1) imbalance).
    """

    def __init__(
        self,
        C: float = 10.0,
        gamma: float | None = None,
        temperature: float = 1.0,
        class_weight=None,
    ):
        self.C = C
        self.gamma = gamma
        self.temperature = temperature
        self.class_weight = class_weight

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.positive_only = True
        return tags

    def fit(self, X, y):
        """Fit one binary SVM per category on the exponential chi-square kernel of the histograms ``X``
        and keep eq. 1's terms: each hyperplane's ``||w_j||`` and mean training distance. Returns ``self``."""
        X, y = validate_data(self, X, y, dtype=float)
        check_classification_targets(y)
        _non_negative(X, "ChiSquareSVM")
        if not (np.isfinite(self.temperature) and self.temperature > 0):
            raise ValueError(f"temperature must be positive, got {float(self.temperature)}")
        self.classes_, yi = np.unique(y, return_inverse=True)
        if len(self.classes_) < 2:
            raise ValueError(f"a classifier needs at least two classes in y, got 1 class: {self.classes_[0]!r}")
        if self.gamma is None:
            dist = chi_square_distance(X)
            mean = float(dist.sum() / max(1, dist.size - len(X)))
            self.gamma_ = 1.0 / mean if mean > 0 else 1.0
        else:
            self.gamma_ = float(self.gamma)
        K = chi_square_kernel(X, gamma=self.gamma_)
        self.X_fit_ = X
        self.svms_, norms, offsets = [], [], []
        for j in range(len(self.classes_)):
            svm = SVC(kernel="precomputed", C=self.C, class_weight=self.class_weight).fit(K, (yi == j).astype(int))
            w_norm = hyperplane_norm(svm, K)
            d_train = svm.decision_function(K) / w_norm
            self.svms_.append(svm)
            norms.append(w_norm)
            offsets.append(float(d_train.mean()))
        self.w_norm_ = np.array(norms)
        self.mean_train_distance_ = np.array(offsets)
        return self

    def hyperplane_distances(self, X) -> np.ndarray:
        """Signed geometric distances ``d_j(x) = f_j(x) / ||w_j||`` (n x M)."""
        check_is_fitted(self)
        X = validate_data(self, X, dtype=float, reset=False)
        _non_negative(X, "ChiSquareSVM")
        K = chi_square_kernel(X, self.X_fit_, gamma=self.gamma_)
        return np.column_stack([s.decision_function(K) for s in self.svms_]) / self.w_norm_[None, :]

    def D(self, X) -> np.ndarray:
        """``D_j(x) = d_j(x) - mean_i d_j(x_i)`` (n x M): eq. 1's per-category term (module docstring)."""
        return self.hyperplane_distances(X) - self.mean_train_distance_[None, :]

    def decision_function(self, X) -> np.ndarray:
        """``D_j(x)`` (n x M); for two classes ``D_1 - D_0`` (n,), scikit-learn's binary convention."""
        D = self.D(X)
        return D[:, 1] - D[:, 0] if len(self.classes_) == 2 else D

    def confidence(self, X) -> np.ndarray:
        """Eq. 1 for each sample."""
        return confidence(self.D(X))

    def predict_proba(self, X) -> np.ndarray:
        """The evidences ``softmax(D(x) / tau)`` over ``classes_`` (rows sum to one)."""
        return softmax(self.D(X) / self.temperature, axis=1)

    def predict(self, X) -> np.ndarray:
        """The category of largest ``D_j(x)`` (eq. 1) for each row of ``X``, one of ``classes_``."""
        D = self.D(X)
        return self.classes_[np.argmax(D, axis=1)]


def simplex_grid(n_cues: int, step: float = 0.1) -> np.ndarray:
    """All weight vectors of ``n_cues`` non-negative multiples of ``step`` summing to one (rows)."""
    if n_cues < 1:
        raise ValueError(f"n_cues must be at least 1, got {n_cues}")
    n = round(1.0 / step)
    if n < 1 or abs(n * step - 1.0) > 1e-9:
        raise ValueError(f"step must divide 1 into a whole number of parts, got {float(step)}")
    rows = [c for c in itertools.product(range(n + 1), repeat=n_cues - 1) if sum(c) <= n]
    return np.array([list(c) + [n - sum(c)] for c in rows], dtype=float) / n


def _supports(E: np.ndarray, w: np.ndarray, rule: str) -> np.ndarray:
    """Eq. 2's normalised supports (n x M) from evidences E (n x L x M) and weights w (L,)."""
    if rule == "sum":
        F = np.einsum("nlm,l->nm", E, w)
    elif rule == "product":
        F = np.exp(np.einsum("nlm,l->nm", np.log(np.maximum(E, 1e-300)), w))
    else:
        F = (E * w[None, :, None]).max(axis=1)
    total = F.sum(axis=1, keepdims=True)
    return np.divide(F, total, out=np.full_like(F, 1.0 / F.shape[1]), where=total > 0)


class EvidenceFusion(ClassifierMixin, BaseEstimator):
    """Linear integration of the evidences of ``n_cues`` classifiers by eq. 2.

    ``X`` holds, per sample, the ``n_cues`` evidence vectors (each over the ``M`` categories of
    ``y``, in the order of ``classes_``) side by side: ``n_cues * M`` columns. Each block is
    re-normalised to sum to one.

    Parameters
    ----------
    n_cues : number of classifiers ``L``.
    rule : ``"sum"``, ``"product"`` or ``"max"`` (the function ``F`` of eq. 2).
    step : grid step of the weight search on the simplex.
    weights : fixed weights (``L`` non-negative numbers, normalised to sum to one); ``None``
        searches them on the data ``fit`` gets (the most samples right, ties broken by the mean
        support of the true category, then by grid order).
    """

    def __init__(self, n_cues: int = 1, rule: str = "sum", step: float = 0.1, weights=None):
        self.n_cues = n_cues
        self.rule = rule
        self.step = step
        self.weights = weights

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.positive_only = True
        return tags

    def _evidences(self, X) -> np.ndarray:
        _non_negative(X, "EvidenceFusion")  # before the width: negative data is refused as such
        M = len(self.classes_)
        if X.shape[1] != self.n_cues * M:
            raise ValueError(
                f"X must hold {self.n_cues} evidence vectors over {M} categories ({self.n_cues * M} "
                f"columns), got {X.shape[1]} feature(s)"
            )
        E = X.reshape(len(X), self.n_cues, M)
        s = E.sum(axis=2, keepdims=True)
        return np.divide(E, s, out=np.full_like(E, 1.0 / M), where=s > 0)

    def fit(self, X, y):
        """Fix eq. 2's weights: ``weights`` normalised, or the simplex grid point that gets the most
        rows of ``X`` right (ties: the mean support of the true category). Returns ``self``."""
        X, y = validate_data(self, X, y, dtype=float)
        check_classification_targets(y)
        if self.rule not in RULES:
            raise ValueError(f"rule must be one of {RULES}, got {self.rule!r}")
        if isinstance(self.n_cues, bool) or not isinstance(self.n_cues, (int, np.integer)) or self.n_cues < 1:
            raise ValueError(f"n_cues must be a positive int, got {self.n_cues!r}")
        self.classes_, yi = np.unique(y, return_inverse=True)
        if len(self.classes_) < 2:
            raise ValueError(f"a classifier needs at least two classes in y, got 1 class: {self.classes_[0]!r}")
        E = self._evidences(X)
        if self.weights is not None:
            w = np.asarray(self.weights, dtype=float)
            if w.shape != (self.n_cues,) or w.min() < 0 or w.sum() <= 0:
                raise ValueError(
                    f"weights must be {self.n_cues} non-negative numbers, not all zero, got {self.weights!r}"
                )
            self.weights_ = w / w.sum()
            return self
        best = None
        for w in simplex_grid(self.n_cues, self.step):
            S = _supports(E, w, self.rule)
            score = (
                float(np.mean(S.argmax(1) == yi)),
                float(np.mean(S[np.arange(len(yi)), yi])),
            )
            if best is None or score > best[0]:
                best = (score, w)
        self.weights_ = best[1]
        return self

    def predict_proba(self, X) -> np.ndarray:
        """Eq. 2's normalised supports over ``classes_``."""
        check_is_fitted(self)
        X = validate_data(self, X, dtype=float, reset=False)
        return _supports(self._evidences(X), self.weights_, self.rule)

    def predict(self, X) -> np.ndarray:
        """The category of largest eq. 2 support for each row of ``X``, one of ``classes_``."""
        S = self.predict_proba(X)
        return self.classes_[np.argmax(S, axis=1)]


class EvidenceSVM(ClassifierMixin, BaseEstimator):
    """Nonlinear integration: a multi-class SVM on the concatenated evidences. It is scikit-learn's
    ``SVC``, which trains one SVM per pair of categories and votes (one-vs-one), its decision values
    reshaped to one column per category; the paper's classifiers are one-against-all, so this is a
    deviation, kept for the nonlinear integration only (the single cues are one-against-all,
    :class:`ChiSquareSVM`).

    Parameters
    ----------
    kernel : ``"rbf"``, ``"chi2"`` (exponential chi-square) or ``"intersection"``.
    C : SVM regularisation.
    gamma : RBF / chi-square width; ``None``: ``1 / (n_features * var(X))`` for RBF (scikit-learn's
        ``"scale"``) and ``1 / mean chi-square distance`` for chi-square.
    """

    def __init__(self, kernel: str = "rbf", C: float = 1.0, gamma: float | None = None):
        self.kernel = kernel
        self.C = C
        self.gamma = gamma

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.positive_only = self.kernel != "rbf"
        return tags

    def _gram(self, A, B):
        if self.kernel == "rbf":
            d2 = (A * A).sum(1)[:, None] - 2 * A @ B.T + (B * B).sum(1)[None, :]
            return np.exp(-self.gamma_ * np.maximum(d2, 0.0))
        if self.kernel == "chi2":
            return chi_square_kernel(A, B, gamma=self.gamma_)
        return histogram_intersection_kernel(A, B)

    def fit(self, X, y):
        """Fit a (one-vs-one) ``SVC`` on the ``kernel`` Gram matrix of the evidences ``X`` (``gamma_``
        as in the class docstring). Returns ``self``."""
        X, y = validate_data(self, X, y, dtype=float)
        check_classification_targets(y)
        if self.kernel not in NONLINEAR_KERNELS:
            raise ValueError(f"kernel must be one of {NONLINEAR_KERNELS}, got {self.kernel!r}")
        if self.kernel != "rbf":
            _non_negative(X, f"EvidenceSVM({self.kernel})")
        self.classes_ = np.unique(y)
        if len(self.classes_) < 2:
            raise ValueError(f"a classifier needs at least two classes in y, got 1 class: {self.classes_[0]!r}")
        if self.gamma is not None:
            self.gamma_ = float(self.gamma)
        elif self.kernel == "rbf":
            var = float(X.var())
            self.gamma_ = 1.0 / (X.shape[1] * var) if var > 0 else 1.0
        else:
            dist = chi_square_distance(X)
            mean = float(dist.sum() / max(1, dist.size - len(X)))
            self.gamma_ = 1.0 / mean if mean > 0 else 1.0
        self.X_fit_ = X
        self.svm_ = SVC(kernel="precomputed", C=self.C, decision_function_shape="ovr").fit(self._gram(X, X), y)
        return self

    def decision_function(self, X):
        """The SVM's decision values for the rows of ``X``, one column per category (one-vs-one votes
        reshaped; n x M, (n,) for two classes)."""
        check_is_fitted(self)
        X = validate_data(self, X, dtype=float, reset=False)
        if self.kernel != "rbf":
            _non_negative(X, f"EvidenceSVM({self.kernel})")
        return self.svm_.decision_function(self._gram(X, self.X_fit_))

    def predict(self, X):
        """The SVM's category for each row of ``X``, one of ``classes_``."""
        check_is_fitted(self)
        X = validate_data(self, X, dtype=float, reset=False)
        if self.kernel != "rbf":
            _non_negative(X, f"EvidenceSVM({self.kernel})")
        return self.svm_.predict(self._gram(X, self.X_fit_))
