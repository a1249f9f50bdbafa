"""Chapter 5's real costs, each timed side by side with a plain alternative, on the stored sample set
(falls back to a seeded synthetic set of the same size if it is missing):

1. eq. 8.5 answered for every sample against every object at once
   (``LinearToleranceClassifier.predict``) against a per-sample, per-object Python loop;
2. the slider's sweep over n: one cross-validated deviation matrix thresholded at every n
   (``rates_over_n``) against re-running the cross-validation for every n;
3. learning a stream one sample at a time by Welford (``partial_fit``) against recomputing the
   batch statistics (``fit``) on everything seen after every sample;
4. recall in the SQLite episodic memory (label index, distances at once) against a linear scan
   in Python over every stored encounter;
5. the camera-error fit's grid (``camera_error_sweep``, cells 4 and 22 of the chapter): eq. 8.5
   cross-validated from the fold statistics on arrays checked once (``cross_val_deviations``)
   against the code it replaced, ``cross_val_answers`` with the classifier (scikit-learn's input
   validation in every fit and predict), kept below; the two tables must be equal to the last bit.
   Timed in CPU seconds (``time.process_time``), so a shared machine does not skew the ratio.
"""

import time

import numpy as np
import pandas as pd
from cpu_timing import best_cpu_of

from recoglib import rng
from recoglib.evaluation import answer_rates
from recoglib.loc import (
    CAMERA_ERROR_SEEDS,
    COLLECTION,
    FEATURE_SETS,
    TOLERANCE_GRID,
    EpisodicMemory,
    LinearToleranceClassifier,
    camera_error_sweep,
    cross_val_answers,
    feature_matrix,
    load_samples,
    rates_over_n,
    with_camera_error,
)
from recoglib.loc.evaluation import FITTED_ROWS


def best_of(fn, repeats=3):
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


def samples() -> pd.DataFrame:
    try:
        return load_samples().dropna(subset=["W"]).reset_index(drop=True)
    except FileNotFoundError:
        g = rng(0)
        means = g.uniform([100, 60, 40, 0.2], [250, 120, 80, 1.2], size=(9, 4))
        rows = [
            {"object": f"obj{i:02d}", "D1": d1, "D2": d2, "D3": d3, "W": w, "SOS": d3 / d1, "AOS": d2 / d1}
            for i, m in enumerate(means)
            for d1, d2, d3, w in m * (1 + 0.02 * g.standard_normal((40, 4)))
        ]
        return pd.DataFrame(rows)


def loop_answers(clf: LinearToleranceClassifier, X: np.ndarray) -> list:
    """Eq. 8.5 the obvious way: every sample, every object, every feature in its band."""
    out = []
    for x in X:
        best, best_dev, matched = None, np.inf, 0
        for i, label in enumerate(clf.classes_):
            dev = max(abs(x[k] - clf.mean_[i, k]) / clf.sigma_[i, k] for k in range(len(x)))
            matched += dev <= clf.n
            if dev < best_dev:
                best, best_dev = label, dev
        out.append(best if matched else "unclassified")
    return out


def sweep_through_classifier(s, scale_sigmas, rel_sigmas, seeds, n=3.0, folds=5) -> pd.DataFrame:
    """``camera_error_sweep`` before (without ``target``): every grid point and seed scored by
    ``cross_val_answers`` with a ``LinearToleranceClassifier``."""
    rows = []
    for sc in scale_sigmas:
        for rel in rel_sigmas:
            rates = {name: [] for name in FITTED_ROWS}
            for seed in seeds:
                noisy = with_camera_error(s, rel, sc, seed=seed)
                for name in FITTED_ROWS:
                    X, y = feature_matrix(noisy, FEATURE_SETS[name])
                    pred = cross_val_answers(LinearToleranceClassifier(n=n), X, y, folds, seed)
                    rates[name].append(answer_rates(y, pred)["C"])
            row = {"scale_sigma": float(sc), "rel_sigma": float(rel)}
            row.update({name: float(np.mean(v)) for name, v in rates.items()})
            row.update({f"{name} sd": float(np.std(v, ddof=1)) if len(v) > 1 else 0.0 for name, v in rates.items()})
            rows.append(row)
    return pd.DataFrame(rows)


def main():
    s = samples()
    X, y = feature_matrix(s, FEATURE_SETS["SOS, AOS, D1, D2, D3, W"])
    clf = LinearToleranceClassifier(n=3.0).fit(X, y)
    t_vec, a = best_of(lambda: clf.predict(X))
    t_loop, b = best_of(lambda: loop_answers(clf, X))
    assert list(a) == b
    print(
        f"eq. 8.5, {len(X)} samples x {len(clf.classes_)} objects x {X.shape[1]} features: "
        f"vectorised {1000 * t_vec:.2f} ms, per-sample loop {1000 * t_loop:.1f} ms, ratio {t_vec / t_loop:.3f}"
    )

    feats = FEATURE_SETS["SOS, AOS"]
    Xs, ys = feature_matrix(s, feats)
    t_once, r = best_of(lambda: rates_over_n(s, feats, TOLERANCE_GRID), repeats=2)

    def per_n():
        return [cross_val_answers(LinearToleranceClassifier(n=n), Xs, ys) for n in TOLERANCE_GRID]

    t_each, answers = best_of(per_n, repeats=2)
    assert np.allclose(r["C"], [100 * np.mean(p == ys) for p in answers])
    print(
        f"slider sweep over {len(TOLERANCE_GRID)} values of n: one deviation matrix {1000 * t_once:.1f} ms, "
        f"cross-validation per n {1000 * t_each:.1f} ms, ratio {t_once / t_each:.3f}"
    )

    order = rng(0).permutation(len(y))

    def welford():
        inc = LinearToleranceClassifier()
        for i in order:
            inc.partial_fit(X[i : i + 1], [y[i]])
        return inc

    def batch():
        for m in range(1, len(order) + 1):
            model = LinearToleranceClassifier().fit(X[order[:m]], y[order[:m]])
        return model

    t_inc, inc = best_of(welford, repeats=2)
    t_batch, bat = best_of(batch, repeats=2)
    np.testing.assert_allclose(inc.mean_, bat.mean_, rtol=1e-12)
    print(
        f"learning a stream of {len(y)} samples: Welford partial_fit {1000 * t_inc:.1f} ms, "
        f"batch fit after every sample {1000 * t_batch:.1f} ms, ratio {t_inc / t_batch:.3f}"
    )

    g = rng(1)
    labels = [f"obj{i:02d}" for i in range(9)]
    n_enc = 9 * 500
    where = g.uniform([0.3, -0.4], [0.8, 0.4], size=(n_enc, 2))
    queries = [(labels[i % 9], tuple(where[i * 37 % n_enc])) for i in range(50)]
    with EpisodicMemory() as memory:
        memory.store.add_many(
            COLLECTION,
            [(labels[i % 9], np.zeros(3), {"where": list(map(float, where[i])), "weight": 0.5}) for i in range(n_enc)],
        )
        everything = memory.encounters()

        def linear_scan():
            out = []
            for label, p in queries:
                best, best_d = None, 0.05
                for e in everything:
                    if e.label == label:
                        d = float(np.hypot(e.where[0] - p[0], e.where[1] - p[1]))
                        if d <= best_d:
                            best, best_d = e, d
                out.append(best.id)
            return out

        t_sql, ids = best_of(lambda: [memory.recall(label, p).id for label, p in queries])
        t_scan, ids_scan = best_of(linear_scan)
        assert ids == ids_scan
    print(
        f"recall, {len(queries)} look-ups among {n_enc} encounters of 9 objects: SQLite label index + numpy "
        f"{1000 * t_sql:.1f} ms, linear scan {1000 * t_scan:.1f} ms, ratio {t_sql / t_scan:.3f}"
    )

    grid = ((0.0, 0.10, 0.20), (0.02, 0.05, 0.08), CAMERA_ERROR_SEEDS)
    t_new, new = best_cpu_of(lambda: camera_error_sweep(s, grid[0], grid[1], seeds=grid[2]))
    t_old, old = best_cpu_of(lambda: sweep_through_classifier(s, *grid))
    pd.testing.assert_frame_equal(new, old, check_exact=True)
    points = len(grid[0]) * len(grid[1]) * len(grid[2])
    print(
        f"camera-error sweep, {points} grid points x seeds, 2 feature sets, 5 folds: fold statistics on "
        f"checked arrays {t_new:.2f} s CPU, classifier with scikit-learn validation {t_old:.2f} s CPU, "
        f"ratio {t_new / t_old:.3f}"
    )


if __name__ == "__main__":
    main()
