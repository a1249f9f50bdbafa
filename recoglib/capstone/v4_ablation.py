"""V4 on the capstone's scene silhouettes, ablated (chapter 10; issue 23, "replace conjectures with
ablations"): what keeps V4's shape below its target on the table, when its learning curve says the
fit is not the limit.

For every held-out (role ``"test"``) object of V4's tables (:func:`recoglib.capstone.v4_silhouettes`:
groups of three primitive-shaped objects on spots of the table, seen from the two look poses
through :func:`recoglib.scenes.capture`), V4's curvedness index is measured five times, each row
changing one thing from the one before:

- ``a``: the silhouette as the robot sees it in the episodes -- the mask of the table-top
  segmentation's candidate matched to the object (:func:`recoglib.scenes.candidates`, the
  pipeline's :class:`~recoglib.tabletop.TabletopParams` and RANSAC seed 0) on the depth of the
  capstone's sensor (``params.sensor``: the sensed world's stereo head), re-cut by colour
  (``params.outline``, :func:`~recoglib.tabletop.candidate_outlines`), neighbours present;
- ``b``: the colour cut removed: the depth segmentation's own mask of the same look;
- ``c``: the sensor made ideal: the depth segmentation on the renderer's exact depth of the same
  look (:class:`~recoglib.sim.sensors.IdealDepth`, the ablation sensor of issue 23), neighbours
  present, no colour cut;
- ``d``: the segmentation made ideal: the simulator's mask of the same object in the same look
  (``CameraImage.mask_of``; no depth enters it), the neighbours kept (what V4 is trained on);
- ``e``: the neighbours removed: the same object alone on the table at the same spot, yaw and look
  pose, the simulator's mask.

Row ``a`` is what the robot measures; each row after it changes one thing from the one before.

**Stored, as paper-scale work is**: the 36 object-looks' silhouettes need the tables' looks
under both sensors and the 36 alone looks rendered (in the v1 world the three rows then kept took
18 s with the tables' looks in the render cache, 5 s with all cached), so ``python -m
recoglib.capstone.reproduce --stage v4_ablation`` stores the rows as ``capstone_v4_ablation``
(curvedness at full precision) and chapter 10 recomputes the table :data:`LIVE_V4_ABLATION` live.

Each measured silhouette is named by V4 fitted as the robot fits it
(:func:`recoglib.capstone.robot_knowledge`: every ``"train"`` silhouette). :func:`v4_scene_ablation`
gives the per-silhouette rows, :func:`v4_ablation_table` the table.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pandas as pd

from recoglib.capstone.robot import SHAPE_OF, _v4_tables, measured_curvedness, silhouette_curvedness
from recoglib.capstone.scene import CapstoneSceneParams, _catalogue, scene_camera
from recoglib.results import load_results
from recoglib.scenes import TableScene, candidates, capture
from recoglib.sim.sensors import IdealDepth
from recoglib.tabletop import TabletopParams, candidate_outlines
from recoglib.v4 import V4_SEGMENTATION_FAILURES, CurvednessClassifier

__all__ = [
    "ABLATION_CONDITIONS",
    "LIVE_V4_ABLATION",
    "NOT_MATCHED",
    "stored_v4_ablation",
    "v4_ablation_table",
    "v4_scene_ablation",
]

#: The rows of the ablation: what the silhouette is (module docstring).
ABLATION_CONDITIONS = {
    "a": "segmentation's mask (stereo depth) re-cut by colour, neighbours present",
    "b": "segmentation's mask (stereo depth), neighbours present",
    "c": "segmentation's mask (exact depth), neighbours present",
    "d": "simulator's mask, neighbours present",
    "e": "simulator's mask, object alone",
}
#: The table of :func:`v4_scene_ablation` chapter 10 recomputes live (``only``) and checks against the
#: stored rows (``capstone_v4_ablation``, ``python -m recoglib.capstone.reproduce --stage v4_ablation``).
LIVE_V4_ABLATION = ("test", 3, 1)
#: The ``failure`` of a row ``a`` whose object no segmentation candidate was matched to.
NOT_MATCHED = "not_matched"


def _segmented(found, i: int, outlines=None) -> tuple[float, str]:
    """:func:`~recoglib.capstone.robot.measured_curvedness` of the mask of the segmentation's
    candidate matched to object ``i`` (its colour-cut outline of ``outlines``,
    :func:`~recoglib.tabletop.candidate_outlines`, when given), or NaN and :data:`NOT_MATCHED`."""
    cand = None if found.segmentation is None else found.of_object(i)
    if cand is None:
        return float("nan"), NOT_MATCHED
    return measured_curvedness(cand.mask if outlines is None else outlines == cand.index)


def v4_scene_ablation(
    params: CapstoneSceneParams | None = None, only: tuple[str, int, int] | None = None
) -> pd.DataFrame:
    """The ablation's silhouettes (module docstring): one row per held-out object, look pose and
    condition (rows ``c`` on the looks of ``params`` with ``depth_sensor=IdealDepth()``; row ``a``
    with ``params.outline``, which must not be None).

    Parameters
    ----------
    params
        The capstone's scene parameters (default :class:`~recoglib.capstone.CapstoneSceneParams`).
    only
        ``("test", g0, turn)``: one table of :func:`recoglib.capstone.v4_silhouettes` (``g0`` its
        first object's index among the held-out objects), as the chapter recomputes live.

    Returns
    -------
    pandas.DataFrame
        Columns ``condition`` (``a`` to ``e``), ``object``, ``cell``, ``pose``, ``shape``
        (the true class), ``curvedness`` (NaN when not measured) and ``failure`` (``""``, a code
        of :data:`recoglib.v4.V4_SEGMENTATION_FAILURES`, or :data:`NOT_MATCHED`).
    """
    params = params or CapstoneSceneParams()
    if only is not None and (len(only) != 3 or only[0] != "test"):
        raise ValueError(f"only must be ('test', g0, turn), got {only!r}")
    if params.outline is None:
        raise ValueError("params.outline must be a ColourRefinement: row a is the colour-cut outline")
    ideal = replace(params, depth_sensor=IdealDepth())
    rows = []
    for _, _, _, group, at, scene in _v4_tables(params, only, roles=("test",)):
        for p_i in range(2):
            camera = scene_camera(params, p_i)
            seen = capture(scene, camera, seed=0, cache_name="capstone", table=params.table)
            found = candidates(seen, params=TabletopParams(), seed=0)
            recut = (
                None
                if found.segmentation is None
                else candidate_outlines(found.segmentation, seen.image, params.outline)
            )
            seen_ideal = capture(scene, scene_camera(ideal, p_i), seed=0, cache_name="capstone", table=params.table)
            found_ideal = candidates(seen_ideal, params=TabletopParams(), seed=0)
            for i, (body, o, cell) in enumerate(zip(seen.bodies, group, at)):
                alone_scene = TableScene((o.spec,), (scene.placements[i],), 0)
                alone = capture(alone_scene, camera, seed=0, cache_name="capstone", table=params.table)
                measured = {
                    "a": _segmented(found, i, recut),
                    "b": _segmented(found, i),
                    "c": _segmented(found_ideal, i),
                    "d": measured_curvedness(seen.image.mask_of(body)),
                    "e": measured_curvedness(alone.image.mask_of(alone.bodies[0])),
                }
                for cond, (c, failure) in measured.items():
                    rows.append(
                        {
                            "condition": cond,
                            "object": o.name,
                            "cell": int(cell),
                            "pose": p_i + 1,
                            "shape": SHAPE_OF[o.category],
                            "curvedness": c,
                            "failure": failure,
                        }
                    )
    return pd.DataFrame(rows, columns=["condition", "object", "cell", "pose", "shape", "curvedness", "failure"])


def stored_v4_ablation() -> pd.DataFrame:
    """The stored rows of :func:`v4_scene_ablation` (``capstone_v4_ablation``), a measured row's
    ``failure`` ``""`` (:func:`recoglib.results.load_results` reads text as text)."""
    return load_results("capstone_v4_ablation")


def v4_ablation_table(rows: pd.DataFrame, v4: CurvednessClassifier) -> pd.DataFrame:
    """The ablation's table from :func:`v4_scene_ablation`'s ``rows`` and a fitted ``v4``: one row
    per condition (``a`` to ``e``, :data:`ABLATION_CONDITIONS`) with ``silhouettes`` (the
    object-looks tried), ``measured``, ``shape right``, ``right %`` (of the measured: shape right /
    measured x 100), ``not measured`` and one column per failure code that occurs
    (:data:`NOT_MATCHED` first, then V4's)."""
    need = {"condition", "shape", "curvedness", "failure"}
    if not need <= set(rows.columns):
        raise ValueError(f"rows must hold the columns {sorted(need)}, got {list(rows.columns)}")
    codes = [NOT_MATCHED, *V4_SEGMENTATION_FAILURES]
    unknown = set(rows["failure"]) - {"", *codes}
    if unknown:
        raise ValueError(f"rows hold failure codes {sorted(unknown)} that are neither V4's nor {NOT_MATCHED!r}")
    seen_codes = [k for k in codes if (rows["failure"] == k).any()]
    out = []
    for cond, what in ABLATION_CONDITIONS.items():
        r = rows[rows["condition"] == cond]
        ok = r[r["failure"] == ""]
        right = int(np.sum(v4.predict(ok["curvedness"].to_numpy()) == ok["shape"].to_numpy())) if len(ok) else 0
        out.append(
            {
                "row": cond,
                "silhouette": what,
                "silhouettes": len(r),
                "measured": len(ok),
                "shape right": right,
                "right %": 100.0 * right / len(ok) if len(ok) else float("nan"),
                "not measured": len(r) - len(ok),
                **{k: int((r["failure"] == k).sum()) for k in seen_codes},
            }
        )
    return pd.DataFrame(out)


#: The outline elongations (major over minor axis) of :func:`elongation_sweep`: from a disc to
#: twice as long as wide, past the citrus fruit of the catalogue (elongation 1.1-1.5 by
#: ``data/catalogues/shape_ranges.toml``, lemons' tips added).
ELONGATIONS = (1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7, 1.8, 1.9, 2.0)


def elongation_sweep(v4: CurvednessClassifier, elongations=ELONGATIONS, minor_px: int = 73) -> pd.DataFrame:
    """V4 on ideal silhouettes that differ in one thing, their elongation: filled ellipses whose
    major axis is ``elongation`` times the minor, ``minor_px`` pixels (73: an 8 cm fruit's width at
    the look's 0.75 m, the camera's focal length being 686 px; the curvedness index depends on the
    outline's size in pixels), no noise, no neighbour, no segmentation. One row per ``elongation``, with
    the silhouette's ``curvedness`` index (chapter 2, eq. 8.3), V4's ``shape`` (eq. 8.4) and its
    posteriors ``P(box)``, ``P(cylinder)``, ``P(sphere)`` (``v4`` fitted as the robot fits it:
    :attr:`recoglib.capstone.RobotKnowledge.v4`)."""
    if not isinstance(v4, CurvednessClassifier):
        raise ValueError(f"v4 must be a fitted recoglib.v4.CurvednessClassifier, got {type(v4).__name__}")
    e = np.asarray(elongations, dtype=float)
    if e.ndim != 1 or len(e) == 0 or not np.isfinite(e).all() or (e < 1.0).any() or (e > 4.0).any():
        raise ValueError(f"elongations must be major/minor axis ratios from 1 to 4, got {elongations!r}")
    if isinstance(minor_px, bool) or not isinstance(minor_px, (int, np.integer)) or not 10 <= minor_px <= 200:
        raise ValueError(f"minor_px must be a whole number of pixels from 10 to 200, got {minor_px!r}")
    b = minor_px / 2.0
    rows = []
    for k in e:
        a = k * b
        h, w = int(2 * b + 40), int(2 * a + 40)
        yy, xx = np.mgrid[:h, :w]
        mask = ((xx - w / 2) / a) ** 2 + ((yy - h / 2) / b) ** 2 <= 1.0
        c = silhouette_curvedness(mask)
        post = v4.predict_proba([c])[0]
        rows.append({"elongation": float(k), "curvedness": c, "shape": str(v4.predict([c])[0])})
        rows[-1] |= {f"P({s})": float(p) for s, p in zip(v4.classes_, post)}
    return pd.DataFrame(rows)


def v4_by_object(
    objects: pd.DataFrame, params: CapstoneSceneParams | None = None, v4: CurvednessClassifier | None = None
) -> pd.DataFrame:
    """V4's answers per primitive-shaped object of stored episodes (``objects``, rows of
    :func:`recoglib.capstone.episode_tables`, found ones only): one row per ``object`` with its
    ``category``, true ``shape``, its size as the catalogue builds it -- ``D1 (cm)`` and ``D2
    (cm)``, the two largest extents of its mesh -- and ``elongation`` (D1 / D2), the
    ``object-looks`` found, and how many V4 named right from the look alone (``right, look
    alone``) and after the exploratory looks (``right``), with ``right %``. With ``v4`` (fitted as
    the robot fits it), also ``right, simulator's mask``: the same looks named right by ``v4`` from
    the simulator's own mask of the object (``mask_curvedness``; an outline it cannot trace counts
    as not named), the object's outline with no sensing and no segmentation."""
    need = {"object", "category", "found", "shape_truth", "shape", "look_shape"}
    if not isinstance(objects, pd.DataFrame) or not need <= set(objects.columns):
        raise ValueError(f"objects must be episode rows with the columns {sorted(need)}")
    if v4 is not None and not isinstance(v4, CurvednessClassifier):
        raise ValueError(f"v4 must be a fitted recoglib.v4.CurvednessClassifier or None, got {type(v4).__name__}")
    if v4 is not None and "mask_curvedness" not in objects.columns:
        raise ValueError("objects has no mask_curvedness column to score v4 on the simulator's masks")
    params = params or CapstoneSceneParams()
    by_name = {o.name: o for per in _catalogue(params).values() for o in per.values()}
    shaped = objects[(objects["shape_truth"].fillna("") != "") & objects["found"].astype(bool)]
    rows = []
    for name, r in shaped.groupby("object", sort=True):
        if name not in by_name:
            raise ValueError(f"objects names {name!r}, which is not an object of the capstone's catalogue")
        lo, hi = np.asarray(by_name[name].spec.local_bounds, dtype=float)
        d = np.sort(hi - lo)[::-1]
        truth = r["shape_truth"].iloc[0]
        rows.append(
            {
                "object": name,
                "category": r["category"].iloc[0],
                "shape": truth,
                "D1 (cm)": round(100 * d[0], 1),
                "D2 (cm)": round(100 * d[1], 1),
                "elongation": round(float(d[0] / d[1]), 2),
                "object-looks": len(r),
                "right, look alone": int((r["look_shape"] == truth).sum()),
                "right": int((r["shape"] == truth).sum()),
            }
        )
        if v4 is not None:
            c = pd.to_numeric(r["mask_curvedness"], errors="coerce").to_numpy(dtype=float)
            traced = c[np.isfinite(c)]
            named = v4.predict(traced) if len(traced) else np.array([])
            rows[-1]["right, simulator's mask"] = int((np.asarray(named) == truth).sum())
    out = pd.DataFrame(rows)
    out["right %"] = (100.0 * out["right"] / out["object-looks"]).round(1)
    return out
