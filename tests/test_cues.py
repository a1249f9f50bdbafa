"""recoglib.cues (chapter 8, Madry et al. 2012): opponent colours, kernels, eq. 1, eq. 2, bags of
words, the protocol's split and views, bad inputs, and the estimators' scikit-learn checks."""

import numpy as np
import pytest
from sklearn.svm import SVC

from recoglib.cues import (
    CUE_CATEGORIES,
    ChiSquareSVM,
    DescriptorParams,
    EvidenceFusion,
    LocalDescriptors,
    ProtocolParams,
    Vocabulary,
    bag_of_words,
    chi_square_kernel,
    confidence,
    dense_sift,
    fit_temperature,
    fpfh,
    histogram_intersection_kernel,
    hog,
    hyperplane_norm,
    load_cue_catalogue,
    object_patch,
    opponent_channels,
    opponent_sift,
    pyramid_length,
    setup_views,
    simplex_grid,
    split_objects,
)


def _image(seed=0, shape=(80, 100)):
    g = np.random.default_rng(seed)
    img = (g.random(shape + (3,)) * 255).astype(np.uint8)
    mask = np.zeros(shape, bool)
    mask[20:60, 30:80] = True
    return img, mask


# ---------------------------------------------------------------------------------------- colour


def test_opponent_transform_on_known_colours():
    rgb = np.array([[[255, 0, 0], [0, 0, 255], [100, 100, 100]]], dtype=np.uint8)
    opp = opponent_channels(rgb)
    assert np.allclose(opp[0, 0], [255 / np.sqrt(2), 255 / np.sqrt(6), 255 / np.sqrt(3)])
    assert np.allclose(opp[0, 1], [0.0, -510 / np.sqrt(6), 255 / np.sqrt(3)])
    # a grey pixel has no colour opponency, only intensity
    assert np.allclose(opp[0, 2], [0.0, 0.0, 300 / np.sqrt(3)])
    # the transform is orthonormal: it keeps the length of an RGB vector
    g = np.random.default_rng(1).integers(0, 256, (5, 7, 3)).astype(np.uint8)
    assert np.allclose(
        np.linalg.norm(opponent_channels(g), axis=2),
        np.linalg.norm(g.astype(float), axis=2),
    )


def test_opponent_sift_concatenates_three_sifts():
    img, mask = _image()
    d = opponent_sift(img, mask)
    s = dense_sift(img, mask)
    assert d.features.shape == (len(s), 384)
    assert np.array_equal(d.positions, s.positions)
    # on a grey image O1 and O2 are flat: their SIFT thirds are all zero
    grey = np.repeat(img[..., :1], 3, axis=2)
    dg = opponent_sift(grey, mask)
    assert np.all(dg.features[:, :256] == 0) and dg.features[:, 256:].any()


# --------------------------------------------------------------------------------------- kernels


def test_chi_square_and_intersection_kernels_match_direct_sums():
    g = np.random.default_rng(2)
    X, Y = g.random((4, 6)), g.random((3, 6))
    X[0, 2] = Y[1, 2] = 0.0  # a bin empty in both: counts zero
    K = chi_square_kernel(X, Y, gamma=0.7)
    H = histogram_intersection_kernel(X, Y)
    for i in range(4):
        for j in range(3):
            chi = sum((a - b) ** 2 / (a + b) for a, b in zip(X[i], Y[j]) if a + b > 0)
            assert K[i, j] == pytest.approx(np.exp(-0.7 * chi))
            assert H[i, j] == pytest.approx(sum(min(a, b) for a, b in zip(X[i], Y[j])))


def test_kernels_reject_bad_histograms():
    with pytest.raises(ValueError, match="non-negative"):
        chi_square_kernel(np.array([[0.5, -0.1]]))
    with pytest.raises(ValueError, match="same number of bins"):
        histogram_intersection_kernel(np.ones((2, 3)), np.ones((2, 4)))
    with pytest.raises(ValueError, match="gamma"):
        chi_square_kernel(np.ones((2, 3)), gamma=0.0)


# ------------------------------------------------------------------------------------------ eq. 1


def test_hyperplane_norm_on_a_linear_svm_with_a_known_hyperplane():
    # two classes mirrored about x = 0: the hyperplane is x = 0 and the distance of (a, b) is a
    X = np.array([[-2.0, 0.0], [-1.0, 1.0], [-1.0, -1.0], [2.0, 0.0], [1.0, 1.0], [1.0, -1.0]])
    y = np.array([0, 0, 0, 1, 1, 1])
    K = X @ X.T
    svm = SVC(kernel="precomputed", C=1e6).fit(K, y)
    w = (svm.dual_coef_ @ X[svm.support_]).ravel()
    assert hyperplane_norm(svm, K) == pytest.approx(np.linalg.norm(w))
    Xt = np.array([[3.0, 5.0], [-0.5, 2.0]])
    d = svm.decision_function(Xt @ X.T) / hyperplane_norm(svm, K)
    assert np.allclose(d, [3.0, -0.5], atol=1e-6)


def test_confidence_of_eq_1():
    D = np.array([[0.2, 1.5, -0.3], [2.0, 2.0, 0.0], [-1.0, -3.0, -2.0]])
    assert np.allclose(confidence(D), [1.3, 0.0, 1.0])
    with pytest.raises(ValueError, match="at least two categories"):
        confidence(np.ones((3, 1)))


def test_chi_square_svm_D_is_distance_minus_training_mean():
    g = np.random.default_rng(3)
    centres = np.eye(3) * 0.8 + 0.1
    X = np.vstack([np.abs(c + g.normal(0, 0.05, (10, 3))) for c in centres])
    y = np.repeat(["a", "b", "c"], 10)
    clf = ChiSquareSVM(C=10.0).fit(X, y)
    D = clf.D(X)
    # by its definition D_j has mean zero over the training samples
    assert np.allclose(D.mean(axis=0), 0.0, atol=1e-9)
    assert np.allclose(D, clf.hyperplane_distances(X) - clf.mean_train_distance_)
    assert (clf.predict(X) == y).all()
    assert np.allclose(clf.confidence(X), confidence(D))
    assert (clf.confidence(X) >= 0).all()
    P = clf.predict_proba(X)
    assert np.allclose(P.sum(axis=1), 1.0)
    assert (np.argmax(P, axis=1) == np.argmax(D, axis=1)).all()


def test_fit_temperature_prefers_sharper_evidence_for_confident_right_answers():
    D = np.array([[3.0, 0.0], [0.0, 3.0], [2.5, 0.0]])
    tau_right = fit_temperature(D, [0, 1, 0])
    tau_wrong = fit_temperature(D, [0, 1, 1])
    assert tau_right < tau_wrong


# ------------------------------------------------------------------------------------------ eq. 2


def test_sum_product_max_rules_on_constructed_evidences():
    # two cues, three categories; cue 1 favours category 0, cue 2 category 2
    e1 = np.array([0.6, 0.3, 0.1])
    e2 = np.array([0.1, 0.4, 0.5])
    X = np.hstack([e1, e2])[None, :]
    w = np.array([0.5, 0.5])
    y = np.array(["x", "y", "z"])
    fit = {
        rule: EvidenceFusion(n_cues=2, rule=rule, weights=w).fit(np.tile(X, (3, 1)), y)
        for rule in ("sum", "product", "max")
    }
    s = w[0] * e1 + w[1] * e2
    p = e1 ** w[0] * e2 ** w[1]
    m = np.maximum(w[0] * e1, w[1] * e2)
    assert np.allclose(fit["sum"].predict_proba(X)[0], s / s.sum())
    assert np.allclose(fit["product"].predict_proba(X)[0], p / p.sum())
    assert np.allclose(fit["max"].predict_proba(X)[0], m / m.sum())
    assert fit["sum"].predict(X)[0] == "x"  # 0.35 against 0.35 and 0.3: first of the tie
    assert fit["product"].predict(X)[0] == "y"  # sqrt(0.12) beats sqrt(0.06) and sqrt(0.05)
    assert fit["max"].predict(X)[0] == "x"


def test_weight_search_finds_the_reliable_cue():
    g = np.random.default_rng(4)
    n, M = 60, 3
    y = g.integers(0, M, n)
    good = np.full((n, M), 0.1)
    good[np.arange(n), y] = 0.8
    noise = g.dirichlet(np.ones(M), n)
    fus = EvidenceFusion(n_cues=2, rule="sum").fit(np.hstack([noise, good]), y)
    assert fus.weights_[1] > 0.5
    assert (fus.predict(np.hstack([noise, good])) == y).all()


def test_simplex_grid():
    grid = simplex_grid(3, 0.1)
    assert len(grid) == 66 and np.allclose(grid.sum(axis=1), 1.0) and grid.min() >= 0
    with pytest.raises(ValueError, match="step"):
        simplex_grid(2, 0.3)


def test_fusion_rejects_wrong_evidence_width():
    with pytest.raises(ValueError, match="2 evidence vectors over 3 categories"):
        EvidenceFusion(n_cues=2).fit(np.ones((3, 5)), [0, 1, 2])


# ----------------------------------------------------------------------------------- bag of words


def test_bag_of_words_counts_and_pyramid():
    words = np.array([0, 1, 1, 2])
    pos = np.array([[0.1, 0.1], [0.9, 0.1], [0.9, 0.2], [0.2, 0.8]])
    h1 = bag_of_words(words, 3)
    assert np.allclose(h1, [0.25, 0.5, 0.25])
    h2 = bag_of_words(words, 3, pos, levels=2)
    assert len(h2) == pyramid_length(3, 2) == 15 and h2.sum() == pytest.approx(1.0)
    # level 0 and level 1 carry equal weight (1/2 each) for a two-level pyramid
    assert np.allclose(h2[:3] * 2, h1)
    cells = h2[3:].reshape(4, 3) * 2
    assert np.allclose(cells[0], [0.25, 0, 0]) and np.allclose(cells[1], [0, 0.5, 0])
    assert np.allclose(cells[2], [0, 0, 0.25]) and np.allclose(cells[3], 0)
    with pytest.raises(ValueError, match="at least one descriptor"):
        bag_of_words(np.array([], int), 3)
    with pytest.raises(ValueError, match="positions"):
        bag_of_words(words, 3, None, levels=2)


def test_vocabulary_encodes_with_nearest_words():
    g = np.random.default_rng(5)
    centres = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]])
    X = np.vstack([c + g.normal(0, 0.3, (50, 2)) for c in centres]).astype(np.float32)
    voc = Vocabulary.fit([LocalDescriptors(X)], 3, seed=0)
    w = voc.words(centres)
    assert len(set(w.tolist())) == 3
    h = voc.encode(LocalDescriptors(np.array([[0.1, 0.0], [9.8, 0.2], [9.9, -0.1]], np.float32)))
    assert sorted(h.tolist()) == pytest.approx([0.0, 1 / 3, 2 / 3])
    assert np.array_equal(Vocabulary.fit([LocalDescriptors(X)], 3, seed=0).centres, voc.centres)


# ------------------------------------------------------------------------------------- bad input


def test_bad_inputs_raise_clear_errors():
    img, mask = _image()
    for fn in (dense_sift, opponent_sift, hog):
        with pytest.raises(ValueError, match="mask is empty"):
            fn(img, np.zeros_like(mask))
        with pytest.raises(ValueError, match="H x W x 3"):
            fn(img[..., 0], mask)
        with pytest.raises(ValueError, match="uint8"):
            fn(img.astype(float), mask)
    with pytest.raises(ValueError, match="mask must have the image's shape"):
        dense_sift(img, mask[:10])
    with pytest.raises(ValueError, match="at least 30 points"):
        fpfh(np.random.default_rng(0).random((10, 3)))
    with pytest.raises(ValueError, match="N x 3"):
        fpfh(np.zeros((100, 2)))
    with pytest.raises(ValueError, match="positive"):
        DescriptorParams(grid_step=0)


def test_object_patch_blacks_out_the_background_and_keeps_a_square():
    img, mask = _image()
    patch, pmask = object_patch(img, mask, 32)
    assert patch.shape == (32, 32, 3) and pmask.shape == (32, 32)
    assert (patch[~pmask] == 0).all() and pmask.any()


def test_fpfh_on_a_sphere_is_33_dimensional_per_point():
    g = np.random.default_rng(6)
    v = g.normal(size=(4000, 3))
    P = 0.04 * v / np.linalg.norm(v, axis=1, keepdims=True)
    d = fpfh(P, viewpoint=(0.0, 0.0, 1.0))
    assert d.features.shape[1] == 33 and len(d) > 100
    # three 11-bin angle histograms, each with the same total mass (Open3D's normalisation)
    parts = d.features.reshape(len(d), 3, 11).sum(axis=2)
    assert np.allclose(parts, parts[0, 0], rtol=1e-3)


# -------------------------------------------------------------------------------------- protocol


def test_split_is_4_1_1_4_and_disjoint():
    objs = load_cue_catalogue()
    assert len(objs) == 140 and {o.category for o in objs} == set(CUE_CATEGORIES)
    s = split_objects(objs, 0)
    assert (len(s.train), len(s.val_single), len(s.val_integration), len(s.test)) == (
        56,
        14,
        14,
        56,
    )
    roles = [set(s.train), set(s.val_single), set(s.val_integration), set(s.test)]
    assert sum(len(r) for r in roles) == len(set().union(*roles)) == 140
    assert split_objects(objs, 0) == s and split_objects(objs, 1) != s


def test_setup_views_mix_unknown_and_training_viewpoints():
    for n in range(9):
        v = setup_views(n, 0, 3)
        assert len(v) == 8 and len(set(v)) == 8
        assert sum(k % 2 for k in v) == n  # odd views lie between the training viewpoints
    assert setup_views(4, 0, 3) == setup_views(4, 0, 3)
    with pytest.raises(ValueError, match="unknown views"):
        setup_views(9, 0, 0, ProtocolParams())


# ------------------------------------------------------------------------------ scenes and tables


def test_scene_layout_places_10_to_15_objects_apart():
    from recoglib.cues.scenes import CueSceneParams, _scene_camera, scene_layout
    from recoglib.scenes import scene_rig

    objs = load_cue_catalogue()
    p = CueSceneParams()
    for seed in range(2):
        scene, placed = scene_layout(objs, seed, p)
        assert 10 <= len(placed) <= 15 and len({o.name for o in placed}) == len(placed)
        assert scene.objects == tuple(o.spec for o in placed) and scene.seed == seed
        for pl in scene.placements:
            assert p.region_x[0] <= pl.xy[0] <= p.region_x[1] and p.region_y[0] <= pl.xy[1] <= p.region_y[1]
        with scene_rig(scene, _scene_camera(p, seed), settle_s=0.0) as (_, bodies):  # none interpenetrates
            assert len(bodies) == len(placed)
    assert scene_layout(objs, 1, p) == scene_layout(objs, 1, p)


def test_summary_and_confusion_matrix():
    import pandas as pd

    from recoglib.cues import figures

    rates = pd.DataFrame(
        {
            "repetition": [0, 1, 0, 1],
            "setup": [4, 4, 4, 4],
            "method": ["A", "A", "B", "B"],
            "kind": ["single"] * 4,
            "cues": ["A", "A", "B", "B"],
            "rule": [""] * 4,
            "rate": [80.0, 90.0, 70.0, 70.0],
        }
    )
    s = figures.rate_summary(rates)
    assert s.loc["A", "rate"] == 85.0 and s.loc["A", "sigma"] == 5.0 and s.loc["B", "sigma"] == 0.0
    preds = pd.DataFrame(
        {
            "method": ["A"] * 4,
            "true": ["ball", "ball", "citrus", "citrus"],
            "predicted": ["ball", "citrus", "citrus", "citrus"],
        }
    )
    cm = figures.confusion_matrix(preds, "A")
    assert cm.loc["ball", "ball"] == 50.0 and cm.loc["ball", "citrus"] == 50.0 and cm.loc["citrus", "citrus"] == 100.0
    with pytest.raises(ValueError, match="no predictions"):
        figures.confusion_matrix(preds, "Z")
