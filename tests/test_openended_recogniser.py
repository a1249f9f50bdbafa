"""View distance, ICD, OCD, ND and the unknown rule (Kasaei et al. 2015, eqs. 3-7) and the
persistent recogniser on a toy memory."""

import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from recoglib.memory import MemoryStore
from recoglib.openended import (
    UNKNOWN,
    OpenEndedRecogniser,
    classify,
    intra_category_distance,
    normalised_distance,
    object_category_distance,
    view_distance,
    view_distance_matrix,
)

# toy memory: category A at x = 0 and 1 (ICD 1), category B at (10, 0) and (10, 3) (ICD 3)
A1, A2 = np.array([[0.0, 0.0]]), np.array([[1.0, 0.0]])
B1, B2 = np.array([[10.0, 0.0]]), np.array([[10.0, 3.0]])


def test_view_distance_is_eq3_and_not_symmetric():
    U = np.array([[0.0, 0.0], [1.0, 0.0]])
    V = np.array([[0.0, 1.0]])
    assert view_distance(U, V) == pytest.approx((1 + np.sqrt(2)) / 2)
    assert view_distance(V, U) == pytest.approx(1.0)


def test_blocked_distance_matrix_equals_the_pairwise_definition():
    g = np.random.default_rng(0)
    views = [g.random((int(g.integers(1, 9)), 6)) for _ in range(23)]
    slow = np.array(
        [[np.mean(np.min(np.linalg.norm(u[:, None] - v[None], axis=2), axis=1)) for v in views] for u in views]
    )
    np.testing.assert_allclose(view_distance_matrix(views, block_rows=7), slow, atol=1e-6)
    np.testing.assert_allclose(view_distance_matrix(views[:5], views[5:]), slow[:5, 5:], atol=1e-6)
    assert (np.diag(view_distance_matrix(views)) == 0).all()
    # A against itself multiplies each pair of blocks once: the numbers of A against a copy of A
    for block_rows in (7, 20, 2048):
        np.testing.assert_allclose(
            view_distance_matrix(views, block_rows=block_rows),
            view_distance_matrix(views, [v.copy() for v in views], block_rows=block_rows),
            rtol=1e-14,
            atol=1e-15,
        )


def test_a_memory_grows_its_distances_as_the_public_function_computes_them():
    g = np.random.default_rng(3)
    views = [g.random((int(g.integers(1, 12)), 9)) for _ in range(40)]
    rec = OpenEndedRecogniser().fit(views, ["a", "b", "c", "d"] * 10)
    ref = np.zeros((40, 40))
    for n in range(1, 40):  # view by view, as teach() adds them: bit for bit
        ref[n, :n] = view_distance_matrix([views[n]], views[:n])[0]
        ref[:n, n] = view_distance_matrix(views[:n], [views[n]])[:, 0]
    np.testing.assert_array_equal(rec._D, ref)
    asked = [g.random((5, 9)) for _ in range(3)]
    d = view_distance_matrix(asked, views)
    for r, row in zip(rec._recognise_many(asked), d, strict=True):
        np.testing.assert_array_equal(r.ocd, [row[k::4].min() for k in range(4)])


def test_icd_ocd_nd_and_unknown_on_a_toy_memory():
    views = [A1, A2, B1, B2]
    labels = ["A", "A", "B", "B"]
    D = view_distance_matrix(views)
    assert intra_category_distance(D[:2, :2]) == pytest.approx(1.0)
    assert intra_category_distance(D[2:, 2:]) == pytest.approx(3.0)
    t = np.array([[0.5, 0.0]])
    ocd = object_category_distance(view_distance_matrix([t], views)[0], labels, ["A", "B"])
    np.testing.assert_allclose(ocd, [0.5, 9.5])
    np.testing.assert_allclose(normalised_distance(ocd, [1.0, 3.0]), [0.5, 9.5 / 3])
    assert classify(ocd, [1.0, 3.0], ["A", "B"], 1.0)[0] == "A"
    far = object_category_distance(view_distance_matrix([np.array([[5.0, 0.0]])], views)[0], labels, ["A", "B"])
    np.testing.assert_allclose(far, [4.0, 5.0])  # ND 4 and 5/3: min 1.67
    assert classify(far, [1.0, 3.0], ["A", "B"], 1.0)[0] == UNKNOWN
    assert classify(far, [1.0, 3.0], ["A", "B"], 2.0)[0] == "B"


def test_single_instance_rule():
    # C has one view: its ICD is the mean of the others' (2); with no ICD at all, nearest neighbour.
    label, nd = classify([4.0, 5.0, 1.0], [1.0, 3.0, np.nan], ["A", "B", "C"], 1.0)
    np.testing.assert_allclose(nd, [4.0, 5 / 3, 0.5])
    assert label == "C"
    label, nd = classify([4.0, 5.0], [np.nan, np.nan], ["A", "B"], 0.5)
    assert label == "A" and np.isnan(nd).all()


def test_recogniser_on_the_toy_memory():
    r = OpenEndedRecogniser(classification_threshold=1.0)
    for v, lab in ((A1, "A"), (A2, "A"), (B1, "B"), (B2, "B")):
        r.teach(v, lab)
    assert r.categories == ["A", "B"]
    assert r.icd() == {"A": pytest.approx(1.0), "B": pytest.approx(3.0)}
    rec = r.recognise(np.array([[5.0, 0.0]]))
    assert rec.label == UNKNOWN
    np.testing.assert_allclose(rec.nd, [4.0, 5 / 3])
    assert r.predict([np.array([[0.5, 0.0]]), np.array([[10.0, 1.0]])]).tolist() == [
        "A",
        "B",
    ]
    p = r.predict_proba([np.array([[0.5, 0.0]])])
    assert p.shape == (1, 2) and p[0, 0] > p[0, 1] and p.sum() == pytest.approx(1.0)


def test_memory_round_trip_gives_the_same_answers(tmp_path):
    path = tmp_path / "memory.sqlite"
    g = np.random.default_rng(1)
    views = [g.random((5, 4)) + k % 3 for k in range(12)]
    r = OpenEndedRecogniser(memory=str(path))
    for k, v in enumerate(views):
        r.teach(v, f"c{k % 3}")
    probes = [g.random((4, 4)) + k for k in range(3)]
    before = [r.recognise(p) for p in probes]
    r.close()
    again = OpenEndedRecogniser(memory=str(path))
    assert again.categories == ["c0", "c1", "c2"] and again.n_views() == 12
    after = [again.recognise(p) for p in probes]
    for x, y in zip(before, after, strict=True):
        assert x.label == y.label
        np.testing.assert_array_equal(x.nd, y.nd)
    again.close()


TEACHER = textwrap.dedent(
    """
    import sys, numpy as np
    from recoglib.openended import OpenEndedRecogniser
    r = OpenEndedRecogniser(memory=sys.argv[1])
    g = np.random.default_rng(0)
    for k in range(100000):
        r.teach(g.random((20, 153)), f"c{k % 4}", meta={"k": k})
        print(k, flush=True)
    """
)


def test_memory_survives_a_killed_teaching_process(tmp_path):
    path = tmp_path / "killed.sqlite"
    proc = subprocess.Popen([sys.executable, "-c", TEACHER, str(path)], stdout=subprocess.PIPE, text=True)
    done = -1
    t0 = time.time()
    while done < 30 and time.time() - t0 < 60:
        done = int(proc.stdout.readline())
    proc.kill()
    proc.wait()
    assert done >= 30
    r = OpenEndedRecogniser(memory=str(path))
    n = r.n_views()
    assert n >= done + 1  # every completed teach is kept (perhaps one more, committed before its print)
    g = np.random.default_rng(0)
    with MemoryStore(path) as store:
        recs = store.records("views")
    for k, rec in enumerate(recs):  # each record whole: the k-th array of the generator, label and meta
        np.testing.assert_array_equal(rec.array, g.random((20, 153)))
        assert rec.label == f"c{k % 4}" and rec.meta == {"k": k}
    assert r.recognise(recs[0].array).label == "c0"
    r.close()


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda r: r.teach(np.zeros((0, 4)), "a"), "non-empty"),
        (lambda r: r.teach(np.array([[np.nan, 0.0]]), "a"), "NaN"),
        (lambda r: r.teach(np.ones((2, 3)), UNKNOWN), "label"),
        (lambda r: r.teach(np.ones((2, 3)), ""), "label"),
        (lambda r: r.recognise(np.ones((2, 3))), "memory is empty"),
    ],
)
def test_bad_inputs(call, message):
    with pytest.raises(ValueError, match=message):
        call(OpenEndedRecogniser())


def test_mismatched_descriptor_length_and_unknown_category():
    r = OpenEndedRecogniser()
    r.teach(np.ones((2, 3)), "a")
    with pytest.raises(ValueError, match="expected 3"):
        r.recognise(np.ones((2, 4)))
    with pytest.raises(ValueError, match="no view in memory"):
        object_category_distance([1.0], ["a"], ["b"])
    with pytest.raises(ValueError, match="classification_threshold"):
        OpenEndedRecogniser(classification_threshold=-1).teach(np.ones((1, 3)), "a")
