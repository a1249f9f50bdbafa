"""The experiments of chapter 8 shared by the paper-scale run (:mod:`recoglib.cues.reproduce`)
and the chapter (Madry et al. 2012, sections IV-B to IV-D): the database of every object's
views, what the chapter recomputes live within its time budget, the segmentation table, and the
choice of the best integration, on counts of test views categorised right (:func:`views_right`,
:func:`integration_counts`, :func:`best_integrations`): two methods with the same count are tied,
whatever their rates' last rounded digit says.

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

import numpy as np
import pandas as pd

from recoglib.cues.catalogue import cue_objects
from recoglib.cues.dataset import DESCRIPTORS, ViewParams, object_views
from recoglib.cues.encodings import TABLE2_WORLDS, Encodings, encode_database, encodings_tables, table2_setup
from recoglib.cues.protocol import ProtocolParams, classify_repetition
from recoglib.results import run_parallel

__all__ = [
    "LIVE_OBJECTS",
    "N_SCENES",
    "REPETITIONS",
    "best_integration",
    "best_integrations",
    "database",
    "integration_counts",
    "live_encodings",
    "live_repetition",
    "live_segmentation",
    "segmentation_table",
    "views_right",
]

#: Repetitions over random object choices (the paper: five).
REPETITIONS = 5
#: Natural scenes (the paper: ten).
N_SCENES = 10
#: The live subset the chapter recomputes within its time budget: one object of each kind of
#: segmentation outcome the chapter discusses -- a lying phone (part missing in some views), a tall
#: bottle (background included in most), a ball and a citrus fruit (the paper's hardest look-alikes).
LIVE_OBJECTS = ("mobile_03", "bottle_07", "ball_03", "citrus_03")


def database(categories=None, params: ViewParams | None = None, n_jobs: int = 1, names=None, world="v1") -> dict:
    """``name -> ObjectViews`` of the objects of ``world`` (:func:`recoglib.cues.cue_objects`; v1,
    the default, is the committed catalogue; a world of :data:`recoglib.cues.TABLE2_WORLDS` is its
    objects seen with its view parameters, :func:`recoglib.cues.table2_setup`, unless ``params``
    is given), of ``categories`` only, or of the objects called ``names`` only, if given."""
    if world in TABLE2_WORLDS:  # a stored world: its objects and, unless given, its view parameters
        world, default = table2_setup(world)
    else:
        default = ViewParams()
    params = default if params is None else params
    objects = [
        o
        for o in cue_objects(world)
        if (categories is None or o.category in categories) and (names is None or o.name in names)
    ]
    views = run_parallel(_views, [(o, params) for o in objects], n_jobs=n_jobs, desc="views")
    return {o.name: v for o, v in zip(objects, views)}


def _views(task):
    obj, params = task
    return object_views(obj, params)


def live_segmentation(params: ViewParams | None = None, world="v1") -> pd.DataFrame:
    """The segmentation table (:func:`segmentation_table`) of the :data:`LIVE_OBJECTS` of ``world``
    (with its view parameters unless ``params`` is given, :func:`database`), rendered, segmented
    and described now if not cached (what the chapter recomputes live)."""
    return segmentation_table(database(params=params, names=LIVE_OBJECTS, world=world))


def live_encodings(stored: Encodings, params: ViewParams | None = None, world="v1") -> pd.DataFrame:
    """The :data:`LIVE_OBJECTS`' views (rendered and described now if not cached) of ``world``,
    encoded with the vocabularies of ``stored`` (:func:`recoglib.cues.load_encodings`), as rows of
    the stored form (:func:`recoglib.cues.encodings_tables`)."""
    db = database(params=params, names=LIVE_OBJECTS, world=world)
    live = encode_database(db, stored.vocabularies, stored.repetition)
    return encodings_tables(live)[0]


def live_repetition(stored: Encodings, params: ProtocolParams | None = None, keep_models: bool = False):
    """``(rates, predictions)`` of the repetition of ``stored`` rerun from its encodings
    (:func:`recoglib.cues.classify_repetition`), as the stored ``cues_rates`` and
    ``cues_predictions`` rows of that repetition. With ``keep_models`` a third item holds the
    trained system (the ``models`` of :func:`recoglib.cues.run_repetition`: the single-cue
    classifiers, every integration and the split), for a look at one view's eq. 1 and eq. 2."""
    out = classify_repetition(stored, ProtocolParams() if params is None else params, keep_models)
    rates, preds = pd.DataFrame(out[0]), pd.DataFrame(out[1])
    return (rates, preds, out[2]) if keep_models else (rates, preds)


def views_right(rows: pd.DataFrame) -> pd.Series:
    """The number of test views categorised right in each row of a rates table (stored
    ``cues_rates`` or :func:`live_repetition`'s): ``rate`` (%, rounded to four decimals) times
    ``n_test`` over 100, as integers.

    Raises
    ------
    ValueError
        If a column is missing, or a rate is not a whole number of its ``n_test`` views (more than
        0.01 of a view from one): the table was not made by the protocol.
    """
    missing = {"rate", "n_test"} - set(rows.columns)
    if missing:
        raise ValueError(f"rows must have the columns 'rate' and 'n_test', missing {sorted(missing)}")
    exact = rows["rate"].to_numpy(float) * rows["n_test"].to_numpy(float) / 100.0
    count = np.rint(exact)
    off = np.abs(exact - count)
    if not np.all(np.isfinite(exact)) or off.max(initial=0.0) > 0.01:
        i = int(np.nanargmax(np.where(np.isfinite(off), off, np.inf)))
        raise ValueError(
            "rows: a rate is not a whole number of its test views, got rate "
            f"{float(rows['rate'].iloc[i])} % of n_test {int(rows['n_test'].iloc[i])} ({float(exact[i])} views)"
        )
    return pd.Series(count.astype(int), index=rows.index, name="views right")


def integration_counts(rows: pd.DataFrame, setup: int = 4) -> pd.DataFrame:
    """Every integration's test views categorised right at Setup-``setup``, summed over the
    repetitions (:func:`views_right`), most first.

    Index ``method``; columns ``kind``, ``cues``, ``rule``, ``views right``, ``views`` (test views
    over the repetitions) and ``rate`` (%, of the summed counts: the mean rate, since every
    repetition has as many test views). Ties in ``views right`` are kept in the order of fewer cues,
    then the method's name.

    Raises
    ------
    ValueError
        If ``rows`` holds no integration at that setup, or the integrations were not scored on the
        same number of test views (their counts could not be compared).
    """
    s = rows[(rows["setup"] == setup) & (rows["kind"] != "single")].assign(right=lambda d: views_right(d))
    if s.empty:
        raise ValueError(f"rows hold no integration at setup {setup}")
    out = s.groupby("method", sort=False).agg(
        kind=("kind", "first"),
        cues=("cues", "first"),
        rule=("rule", "first"),
        right=("right", "sum"),
        views=("n_test", "sum"),
    )
    if out["views"].nunique() != 1:
        raise ValueError(
            f"the integrations at setup {setup} were scored on different numbers of test views: "
            f"{sorted(int(v) for v in out['views'].unique())}"
        )
    out["n_cues"] = out["cues"].str.count(r"\+") + 1
    out = out.reset_index().sort_values(["right", "n_cues", "method"], ascending=[False, True, True])
    out["rate"] = 100.0 * out["right"] / out["views"]
    return out.set_index("method").drop(columns="n_cues").rename(columns={"right": "views right"})


def best_integrations(rows: pd.DataFrame, setup: int = 4) -> list[tuple[tuple[str, ...], str]]:
    """Every integration with the most test views right at Setup-``setup`` over the repetitions
    (:func:`integration_counts`): ``[(cues, rule or kernel), ...]``, all the tied ones, the one
    with fewer cues first (then by the method's name).

    The choice is made on the integer counts, not on the stored rates (rounded to four decimals),
    so two methods with the same count are returned together rather than split by rounding.
    """
    counts = integration_counts(rows, setup)
    top = counts[counts["views right"] == counts["views right"].iloc[0]]
    return [(tuple(c.split("+")), r) for c, r in zip(top["cues"], top["rule"])]


def best_integration(rows: pd.DataFrame, setup: int = 4) -> tuple[tuple[str, ...], str]:
    """``(cues, rule)`` of the best integration at Setup-``setup`` (:func:`best_integrations`),
    one of several if they are tied: the one with the fewest cues (fewest descriptors to compute),
    then the first by the method's name. The natural scenes use it."""
    return best_integrations(rows, setup)[0]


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
