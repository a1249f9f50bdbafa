"""Chapter 2's stored views (``v4_views``): rows measured live equal the stored ones, and the
stored rows give back the tables the chapter's measuring functions give."""

import json

import numpy as np
import pandas as pd
import pytest

from recoglib import results
from recoglib.v4.catalogue import load_v4_catalogue
from recoglib.v4.experiment import measure_views
from recoglib.v4.protocol import SLANT_READINGS, measure_reading
from recoglib.v4.stored import (
    CHAIN_CODE_COLUMNS,
    VIEW_KEYS,
    VIEW_KINDS,
    VIEWS_NAME,
    load_views,
    measure_view_rows,
    remeasure,
    views_of,
)
from recoglib.v4.views import V4ViewSource


@pytest.fixture(scope="module")
def objects():
    return load_v4_catalogue()


@pytest.fixture(scope="module")
def stored():
    return load_views()


def test_stored_views_hold_every_kind_and_the_chapter_counts(stored):
    assert list(dict.fromkeys(stored["kind"])) == list(VIEW_KINDS)
    assert not stored.duplicated(VIEW_KEYS).any()
    measured = stored[stored["kind"].isin(["train", "slants", "sweep"])]
    assert len(measured.drop_duplicates(["number", "azimuth_deg", "elevation_deg"])) == 356
    assert measured["curvedness"].notna().all()
    margins = stored[stored["kind"].isin(["train", "slants"])][["background_max", "object_low"]]
    assert margins.notna().all().all()


def test_a_seeded_subset_measured_live_equals_the_stored_rows(objects, stored, tmp_path, monkeypatch):
    monkeypatch.setenv("RECOGLIB_CACHE", str(tmp_path))
    with V4ViewSource() as source:
        live = remeasure(source, objects, stored, n=3, seed=1)
    assert len(live) == 3
    results.assert_matches_stored(live, stored, keys=VIEW_KEYS)
    changed = live.copy()
    changed.loc[0, CHAIN_CODE_COLUMNS[5]] += 1e-6
    with pytest.raises(AssertionError, match="f005"):
        results.assert_matches_stored(changed, stored, keys=VIEW_KEYS)


def test_rows_give_back_the_measured_tables(objects, tmp_path, monkeypatch):
    monkeypatch.setenv("RECOGLIB_CACHE", str(tmp_path))
    monkeypatch.setenv("RECOGLIB_RESULTS", str(tmp_path / "results"))
    few = [o for o in objects if o.number in (8, 14)]  # a training sphere and a test bottle
    with V4ViewSource() as source:
        rows = pd.concat([measure_view_rows(source, few, k) for k in ("slants", "elevation")], ignore_index=True)
        table, F = measure_views(source, few, "slants")
        reading = measure_reading(source, few, SLANT_READINGS["elevation"])
    # through the stored table: its CSV and its manifest's column kinds (a measured view's failure "")
    results.write_results(VIEWS_NAME, rows, {}, seeds=None, elapsed=0.0)
    back = results.load_results(VIEWS_NAME)
    committed = json.loads((results.RESULTS_DIR / f"{VIEWS_NAME}.manifest.json").read_text())
    assert results.load_manifest(VIEWS_NAME)["column_kinds"] == committed["column_kinds"]  # failure: text
    got, got_F, margins = views_of(back, "slants")
    pd.testing.assert_frame_equal(got, table)
    assert np.array_equal(got_F, F)
    assert margins.shape == (len(table), 2) and np.isfinite(margins).all()
    got_reading, reading_F, reading_margins = views_of(back, "elevation")
    pd.testing.assert_frame_equal(got_reading, reading)
    assert np.isnan(reading_margins).all() and np.isnan(reading_F).all()


def test_only_keeps_the_named_views(objects, tmp_path, monkeypatch):
    monkeypatch.setenv("RECOGLIB_CACHE", str(tmp_path))
    bottle = [o for o in objects if o.number == 14]
    with V4ViewSource() as source:
        rows = measure_view_rows(source, bottle, "sweep", only={(14, 30.0, 20.0)})
        assert source.rendered == 1
        with pytest.raises(ValueError, match="no view of kind 'sweep'"):
            measure_view_rows(source, bottle, "sweep", only={(14, 30.0, 25.0)})
    assert rows[["number", "azimuth_deg", "elevation_deg", "slant_deg"]].values.tolist() == [[14, 30.0, 20.0, 20.0]]


def test_bad_kind_and_missing_kind(objects, stored):
    with pytest.raises(ValueError, match="kind must be one of"):
        measure_view_rows(None, objects, "test")
    with pytest.raises(ValueError, match="kind must be one of"):
        views_of(stored, "slant")
    with pytest.raises(ValueError, match="no view of kind 'sweep'"):
        views_of(stored[stored["kind"] != "sweep"], "sweep")
    with pytest.raises(ValueError, match="n must"):
        remeasure(None, objects, stored, n=0)
