"""The experiments of chapter 8 shared by the paper-scale run (:mod:`recoglib.cues.reproduce`)
and the chapter (Madry et al. 2012, sections IV-B to IV-D): the database of every object's
views, what the chapter recomputes live within its time budget, the segmentation table, and the
choice of the best integration.

**What the chapter recomputes live.** Rendering, segmenting and describing all 2240 views takes
the paper-scale run about ten minutes on two cores, beyond a chapter's budget. The chapter
renders the views of :data:`LIVE_OBJECTS` afresh (:func:`live_segmentation`) and encodes them
with repetition 0's stored vocabularies (:func:`live_encodings`): both must equal the stored
rows. It then reruns repetition 0 from the stored encodings of every view
(:func:`live_repetition`: every SVM, temperature, weight search and nonlinear integration, at
every setup), whose rates and predictions must equal the stored ones. Only the vocabularies'
k-means and the other 136 objects' descriptors are not recomputed.
"""

from __future__ import annotations

import pandas as pd

from recoglib.cues.catalogue import load_cue_catalogue
from recoglib.cues.dataset import DESCRIPTORS, ViewParams, object_views
from recoglib.cues.encodings import Encodings, encode_database, encodings_tables
from recoglib.cues.protocol import ProtocolParams, classify_repetition
from recoglib.results import run_parallel

__all__ = [
    "LIVE_OBJECTS",
    "N_SCENES",
    "REPETITIONS",
    "best_integration",
    "database",
    "live_encodings",
    "live_repetition",
    "live_segmentation",
    "segmentation_table",
]

#: Repetitions over random object choices (the paper: five).
REPETITIONS = 5
#: Natural scenes (the paper: ten).
N_SCENES = 10
#: The live subset the chapter recomputes within its time budget: one object of each kind of
#: segmentation outcome the chapter discusses -- a lying phone (part missing in some views), a tall
#: bottle (background included in most), a ball and a citrus fruit (the paper's hardest look-alikes).
LIVE_OBJECTS = ("mobile_03", "bottle_07", "ball_03", "citrus_03")


def database(categories=None, params: ViewParams | None = None, n_jobs: int = 1, names=None) -> dict:
    """``name -> ObjectViews`` of the catalogue's objects (of ``categories`` only, or of the objects
    called ``names`` only, if given)."""
    params = ViewParams() if params is None else params
    objects = [
        o
        for o in load_cue_catalogue()
        if (categories is None or o.category in categories) and (names is None or o.name in names)
    ]
    views = run_parallel(_views, [(o, params) for o in objects], n_jobs=n_jobs, desc="views")
    return {o.name: v for o, v in zip(objects, views)}


def _views(task):
    obj, params = task
    return object_views(obj, params)


def live_segmentation(params: ViewParams | None = None) -> pd.DataFrame:
    """The segmentation table (:func:`segmentation_table`) of the :data:`LIVE_OBJECTS`, rendered,
    segmented and described now if not cached (what the chapter recomputes live)."""
    return segmentation_table(database(params=params, names=LIVE_OBJECTS))


def live_encodings(stored: Encodings, params: ViewParams | None = None) -> pd.DataFrame:
    """The :data:`LIVE_OBJECTS`' views (rendered and described now if not cached) encoded with the
    vocabularies of ``stored`` (:func:`recoglib.cues.load_encodings`), as rows of the stored form
    (:func:`recoglib.cues.encodings_tables`)."""
    live = encode_database(database(params=params, names=LIVE_OBJECTS), stored.vocabularies, stored.repetition)
    return encodings_tables(live)[0]


def live_repetition(stored: Encodings, params: ProtocolParams | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``(rates, predictions)`` of the repetition of ``stored`` rerun from its encodings
    (:func:`recoglib.cues.classify_repetition`), as the stored ``cues_rates`` and
    ``cues_predictions`` rows of that repetition."""
    rows, preds = classify_repetition(stored, ProtocolParams() if params is None else params)
    return pd.DataFrame(rows), pd.DataFrame(preds)


def best_integration(rows: pd.DataFrame):
    """``(cues, rule)`` of the integration with the best mean Setup-50 rate."""
    s50 = rows[(rows["setup"] == 4) & (rows["kind"] != "single")]
    best = s50.groupby(["cues", "rule"])["rate"].mean().idxmax()
    return tuple(best[0].split("+")), best[1]


def segmentation_table(db: dict) -> pd.DataFrame:
    """One row per object and view: segmentation quality and the descriptors' failure codes."""
    rows = []
    for name, v in db.items():
        for k in range(len(v.quality["iou"])):
            row = {"object": name, "category": v.obj.category, "view": k}
            row.update({q: v.quality[q][k].item() for q in ("missing", "extra", "iou", "imperfect", "n_points", "arm")})
            row.update({f"failure_{d}": v.failures[d][k] for d in DESCRIPTORS})
            rows.append(row)
    return pd.DataFrame(rows)
