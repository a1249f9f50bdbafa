"""What the capstone's robot knows, kept as stored tables (recoglib.capstone.robot, --stage knowledge):
the tables round-trip bit for bit and build the categoriser the live first stage builds."""

import numpy as np
import pandas as pd
import pytest

from recoglib.capstone import CapstoneSceneParams, RejectRule, categoriser_params, chapter8_integration, robot_knowledge
from recoglib.capstone.robot import (
    KNOWLEDGE_TABLES,
    _dense_floats,
    _read_exact,
    _sparse_floats,
    _stored_tables,
    knowledge_params,
)
from recoglib.cues import (
    SENSED_WORLD,
    Encodings,
    Vocabulary,
    encodings_from_tables,
    encodings_tables,
    integration_counts,
    load_cue_catalogue,
    method_name,
    table2_name,
)
from recoglib.cues.categoriser import CategoriserParams, categoriser_from_encodings
from recoglib.results import load_manifest, load_results, result_paths


def test_histograms_as_text_read_back_to_the_same_floats():
    g = np.random.default_rng(0)
    x = np.where(g.random(300) < 0.3, g.dirichlet(np.ones(300)) * 10.0 ** g.integers(-12, 3, 300), 0.0)
    x[[0, 7]] = [1 / 3, np.nextafter(0.1, 1.0)]
    back = _dense_floats(_sparse_floats(x), len(x))
    assert back.tobytes() == x.tobytes()
    assert _sparse_floats(np.zeros(4)) == "" and not _dense_floats("", 4).any()
    with pytest.raises(ValueError, match="bin 9"):
        _dense_floats("9:0.5", 4)


def test_a_table_of_17_digit_floats_reads_back_exactly(tmp_path):
    g = np.random.default_rng(1)
    c = g.random(2000) * 10.0 ** g.integers(-8, 2, 2000)
    pd.DataFrame({"curvedness": [f"{v:.17g}" for v in c], "role": [""] * len(c)}).to_csv(
        tmp_path / "t.csv", index=False
    )
    back = _read_exact(tmp_path / "t.csv")
    assert back["curvedness"].to_numpy().tobytes() == c.tobytes()
    assert (back["role"] == "").all()  # empty cells stay empty strings, not NaN


def _synthetic_encodings():
    """Encodings of 14 catalogue objects (two categories) with random vocabularies and counts."""
    cat = load_cue_catalogue()
    objs = {c: [o for o in cat if o.category == c][:6] for c in ("ball", "mug")}
    unknown = [o for o in cat if o.category == "tube"][:2]
    g = np.random.default_rng(2)
    vocabs = {
        "HoG": Vocabulary(g.random((6, 4)).astype(np.float32), 2),
        "FPFH": Vocabulary(g.random((5, 3)).astype(np.float32), 1),
    }
    counts, fails = {d: {} for d in vocabs}, {d: {} for d in vocabs}
    everyone = [o for v in objs.values() for o in v] + unknown
    for d, v in vocabs.items():
        for o in everyone:
            bias = 3 * (o.category == "mug")
            for k in range(4):
                c = g.integers(0, 4, (4 ** (v.levels - 1), v.n_words))
                c[:, bias % v.n_words] += 5
                failed = d == "FPFH" and k == 3 and o is everyone[0]
                counts[d][(o.name, k)] = None if failed else c
                fails[d][(o.name, k)] = "too_few_points" if failed else ""
    enc = Encodings(0, tuple(everyone), vocabs, counts, fails)
    roles = tuple([o for v in objs.values() for o in v[i : i + n]] for i, n in ((0, 4), (4, 1), (5, 1))) + (unknown,)
    return enc, roles, everyone


def test_the_categoriser_built_from_the_stored_tables_is_the_one_built_from_the_encodings():
    enc, roles, everyone = _synthetic_encodings()
    params = CategoriserParams(("HoG", "FPFH"), words=(("HoG", 6), ("FPFH", 5)), C_grid=(1.0, 10.0))
    live = categoriser_from_encodings(enc, *roles, params=params)
    counts, vocabularies = encodings_tables(enc)
    stored = categoriser_from_encodings(encodings_from_tables(counts, vocabularies, everyone), *roles, params=params)
    X = np.hstack([enc.histograms(c, [(o.name, k) for o in everyone for k in range(4)]) for c in params.cues])
    assert stored.threshold_ == live.threshold_
    assert np.array_equal(stored.fusion_.weights_, live.fusion_.weights_)
    for f in ("predict_proba", "confidence", "predict"):
        assert np.array_equal(getattr(stored, f)(X), getattr(live, f)(X))
    with pytest.raises(ValueError, match="no vocabulary"):
        categoriser_from_encodings(enc, *roles, params=CategoriserParams(("SIFT", "FPFH")))


def test_the_stored_knowledge_is_the_default_parameters_and_refuses_others():
    for name, keys in KNOWLEDGE_TABLES.items():
        assert load_manifest(name)["params"] == knowledge_params(), f"{name} stored for other parameters"
        stored = _read_exact(result_paths(name)[0])
        assert not stored.duplicated(list(keys)).any()
    assert knowledge_params()["scene"]["world"] == SENSED_WORLD  # chapter 8's sensed world
    assert knowledge_params(CapstoneSceneParams(world="v1")) != knowledge_params()
    other = RejectRule(validation_seeds=(7,))
    assert knowledge_params(reject=other) != knowledge_params()
    assert _stored_tables(CapstoneSceneParams(), other, required=False) is None
    with pytest.raises(ValueError, match="other parameters"):
        robot_knowledge(reject=other, stored=True)
    with pytest.raises(ValueError, match="stored must be"):
        robot_knowledge(stored="yes")


def test_the_stored_validation_rows_and_silhouettes_hold_what_the_reject_rule_needs():
    tables = _stored_tables(CapstoneSceneParams(), RejectRule(), required=True)
    val = tables["capstone_validation"]
    assert sorted(set(val["validation seed"])) == list(RejectRule().validation_seeds)
    assert {"unclassified"} < set(val["category"]) and (val["histogram"] != "").all()
    sil = tables["capstone_silhouettes"]
    assert sil["curvedness"].dtype == float and set(sil["role"]) == {"train", "test"}
    enc = tables["capstone_encodings"]
    assert enc["object"].nunique() == 46 and set(enc["descriptor"]) == set(categoriser_params().cues)


def test_the_capstone_categoriser_integrates_as_chapter_8s_best_in_its_world():
    cues, rule = chapter8_integration(CapstoneSceneParams().world)
    params = categoriser_params()
    assert (params.cues, params.rule) == (cues, rule) == (("SIFT", "opponentSIFT", "HoG", "FPFH"), "product")
    # the most test views right of chapter 8's sensed world, alone (the next is 39 views behind)
    counts = integration_counts(load_results(table2_name("cues_rates", SENSED_WORLD)))
    assert counts.index[0] == method_name(cues, rule) and counts["views right"].iloc[1] < counts["views right"].iloc[0]
    # the chapter 8 defaults are not the capstone's (they are chapter 9's triple, tied best in v1)
    assert CategoriserParams().cues != params.cues and CategoriserParams().views != params.views
