"""Many seeded views of many boxes in the rig: stereo and point-cloud dimensions against the truth.

The thesis reports no accuracy for its stereo dimensions (section 8.4.3); this module measures
ours. :func:`sample_views` draws viewpoints (box, yaw on the table, camera azimuth, elevation and
distance) from a seed; :func:`run_survey` places each box in the rig, renders the stereo pair,
measures it with :func:`~recoglib.dorsal.stereo_box.measure_box_stereo` and
:func:`~recoglib.dorsal.cloud_box.measure_box_cloud_capture`, and tabulates relative errors and
failure reasons; :func:`summarise` condenses the table. The box catalogue is
``data/catalogues/dorsal_boxes.toml``.

**Sensors.** Every view is measured as the thesis robot's stereo head records it
(:mod:`recoglib.dorsal.head`): the images through the camera's noise and the left depth by
semi-global matching of the pair. The view is rendered once and recorded by
:func:`~recoglib.dorsal.head.record_pair`; the ablation (``ablation=True``, the default) measures
the rendered pair too, its images as rendered and its depth the renderer's exact buffer
(``IdealDepth``), as the methods ``stereo_ideal`` and ``cloud_ideal``. The thesis's corner method
reads the images only, so the head changes it through the image noise alone; the cloud reads the
depth.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from recoglib import rng
from recoglib.catalogue import Field, load_catalogue
from recoglib.dorsal.cloud_box import measure_box_cloud_capture
from recoglib.dorsal.head import DEPTH_SENSOR, IMAGE_NOISE, record_pair
from recoglib.dorsal.stereo_box import measure_box_stereo
from recoglib.paths import DATA_DIR
from recoglib.progress import progress
from recoglib.sim import ObjectSpec

__all__ = [
    "ABLATION_ROWS",
    "SURVEY_FIELDS",
    "FRACTIONS",
    "BoxItem",
    "load_boxes",
    "sample_views",
    "measure_capture",
    "run_survey",
    "summarise",
    "survey_methods",
    "box_sensor_ablation",
    "percent_table",
    "face_angle_deg",
    "success_by_angle",
    "unchanged_by_sensor",
]

CATALOGUE = DATA_DIR / "catalogues" / "dorsal_boxes.toml"


#: The chapter field of the box catalogue (the rest are ObjectSpec fields, in metres).
SURVEY_FIELDS = (
    Field(
        "kind",
        str,
        choices=("flat", "elongated", "compact"),
        doc="what the CIP populations should prefer (SOS: flat, AOS: elongated, neither: compact)",
    ),
)


@dataclass(frozen=True)
class BoxItem:
    """A catalogue box: ``size_mm`` along its own x, y, z (z up), RGBA ``color``, ``kind``."""

    name: str
    size_mm: tuple[float, float, float]
    color: tuple[float, float, float, float]
    kind: str

    @property
    def size_m(self) -> tuple[float, float, float]:
        """``size_mm`` in metres."""
        return tuple(v / 1000.0 for v in self.size_mm)

    @property
    def dims_mm(self) -> np.ndarray:
        """True principal dimensions D1 >= D2 >= D3 (mm)."""
        return -np.sort(-np.asarray(self.size_mm, float))


def load_boxes(path: str | Path | None = None) -> list[BoxItem]:
    """Read the box catalogue (:mod:`recoglib.catalogue` format: box ObjectSpec fields in metres plus
    ``kind``); sizes are returned in millimetres, rounded to the micrometre."""
    p = Path(path) if path is not None else CATALOGUE
    items = []
    for e in load_catalogue(p, SURVEY_FIELDS):
        if e.spec.shape != "box":
            raise ValueError(f"catalogue {p.name}: object {e.name!r} must be a box, got shape {e.spec.shape!r}")
        size_mm = tuple(round(1000.0 * v, 6) for v in e.spec.size)
        items.append(BoxItem(e.name, size_mm, e.spec.color, e["kind"]))
    return items


def sample_views(
    boxes,
    n_views: int,
    seed: int = 0,
    azimuth_deg=(-45.0, 45.0),
    elevation_deg=(30.0, 55.0),
    distance_m=(0.40, 0.60),
    yaw_deg=(0.0, 90.0),
) -> pd.DataFrame:
    """``n_views`` seeded viewpoints: box (cycled through ``boxes``), yaw, azimuth, elevation, distance.

    The defaults cover the thesis protocol (viewpoints spread over 90 degrees of azimuth at
    about 40 degrees of elevation, Table 8.1) with some spread in elevation and distance.
    """
    if n_views <= 0:
        raise ValueError(f"n_views must be positive, got {n_views}")
    boxes = list(boxes)
    if not boxes:
        raise ValueError("no boxes given")
    g = rng(seed)
    uni = lambda r: g.uniform(r[0], r[1], size=n_views)  # noqa: E731
    return pd.DataFrame(
        {
            "box": [boxes[i % len(boxes)].name for i in range(n_views)],
            "yaw_deg": uni(yaw_deg),
            "azimuth_deg": uni(azimuth_deg),
            "elevation_deg": uni(elevation_deg),
            "distance_m": uni(distance_m),
        }
    )


def _record(key: str, m, truth: np.ndarray, row: dict) -> None:
    """``row`` += method ``key``'s ``_ok``, ``_reason``, ``_D1..3`` (mm) and ``_err1..3`` of measurement ``m``."""
    row[f"{key}_ok"] = m.ok
    row[f"{key}_reason"] = m.reason if not m.ok else "ok"
    for i in range(3):
        row[f"{key}_D{i + 1}"] = m.dims_mm[i] if m.ok else np.nan
        row[f"{key}_err{i + 1}"] = (m.dims_mm[i] - truth[i]) / truth[i] if m.ok else np.nan


def measure_capture(
    capture, body_id: int, true_dims_mm, table_z: float, methods=("stereo", "cloud"), erode_px: int = 0
) -> dict:
    """Stereo and cloud measurements of one capture, as a flat record of errors and reasons.

    ``methods`` names the columns' prefixes: the stereo-corner method's (None: not measured),
    then the cloud's; ``erode_px``: the cloud's outline left out (:func:`measure_box_cloud_capture`)."""
    truth = -np.sort(-np.asarray(true_dims_mm, float))
    row = {}
    stereo_key, cloud_key = methods
    if stereo_key is not None:
        _record(stereo_key, measure_box_stereo(capture, body_id=body_id, strict=False), truth, row)
    cloud = measure_box_cloud_capture(capture, body_id, table_z=table_z, strict=False, erode_px=erode_px)
    _record(cloud_key, cloud, truth, row)
    return row


def _table_top(rig) -> float:
    """The rig's table-top height (m)."""
    top = getattr(rig, "table_top_z", None)
    return float(top if top is not None else rig.table.top_z)


def run_survey(
    rig,
    views: pd.DataFrame,
    boxes,
    xy=(0.55, 0.0),
    seed: int = 0,
    depth_sensor=DEPTH_SENSOR,
    image_noise=IMAGE_NOISE,
    ablation: bool = True,
    cloud_erosions=(),
) -> pd.DataFrame:
    """Measure every view of ``views`` in ``rig`` (free camera, robot hidden); one row per view.

    Each box is placed upright at ``xy`` with the view's yaw, the pair is rendered by the rig's
    camera (which must have no sensors of its own) and recorded by the stereo head,
    :func:`~recoglib.dorsal.head.record_pair` with seed ``seed + i`` for view ``i``,
    ``depth_sensor`` and ``image_noise`` (by default the thesis head's, :mod:`recoglib.dorsal.head`),
    measured, and the box removed again. Columns: the view, the true D1-D3, and per method
    (``stereo``: the corners, :func:`~recoglib.dorsal.stereo_box.measure_box_stereo`; ``cloud``:
    :func:`~recoglib.dorsal.cloud_box.measure_box_cloud_capture`) ``_ok``, ``_reason``, ``_D1..3``
    (mm) and ``_err1..3`` (signed relative errors). ``ablation`` adds ``stereo_ideal`` and
    ``cloud_ideal``, the same two methods on the rendered pair (exact images and depth) of the same
    render. ``cloud_erosions`` (pixels) adds, for each ``k``, ``cloud_e<k>``: the cloud on the
    recorded pair with the silhouette's outline of ``k`` pixels left out (``erode_px``). A tqdm bar
    shows progress when run interactively (silenced by ``TQDM_DISABLE=1``).

    Raises ``ValueError`` when the rig's camera has a depth sensor, image noise or sensor noise
    (the survey records the pair itself).
    """
    camera = rig.camera
    if camera.depth_sensor is not None or camera.image_noise is not None or camera.noise is not None:
        raise ValueError(
            "run_survey records the pair itself: the rig's camera must have no depth_sensor, image_noise or noise "
            "(give the sensors as depth_sensor= and image_noise=)"
        )
    by_name = {b.name: b for b in boxes}
    rows = []
    for i, view in enumerate(progress(views.itertuples(index=False), total=len(views), desc="survey", unit="view")):
        item = by_name[view.box]
        spec = ObjectSpec(item.name, shape="box", size=item.size_m, color=item.color)
        obj = rig.add_object(spec, xy, yaw_rad=np.radians(view.yaw_deg))
        try:
            top = _table_top(rig)
            target = (xy[0], xy[1], top + item.size_m[2] / 2)
            viewpoint = (target, view.azimuth_deg, view.elevation_deg, view.distance_m)
            rendered = rig.free_camera_capture(*viewpoint, seed=seed + i)
            row = dict(view._asdict())
            row.update({f"D{k + 1}": v for k, v in enumerate(item.dims_mm)})
            recorded = record_pair(rendered, seed + i, depth_sensor=depth_sensor, image_noise=image_noise)
            row.update(measure_capture(recorded, obj.body, item.dims_mm, top))
            if ablation:
                row.update(measure_capture(rendered, obj.body, item.dims_mm, top, ("stereo_ideal", "cloud_ideal")))
            for k in cloud_erosions:
                row.update(measure_capture(recorded, obj.body, item.dims_mm, top, (None, f"cloud_e{int(k)}"), int(k)))
            rows.append(row)
        finally:
            rig.remove_object(obj)
    return pd.DataFrame(rows)


def survey_methods(df: pd.DataFrame) -> list[str]:
    """The methods a survey table holds (``stereo``, ``cloud``, ``stereo_ideal``, ``cloud_ideal``), in column order."""
    return [c[: -len("_ok")] for c in df.columns if c.endswith("_ok")]


def summarise(df: pd.DataFrame, within: float = 0.05, methods=("stereo", "cloud")) -> pd.DataFrame:
    """Per method: views, success rate, median and 95th-percentile absolute relative error over all three
    dimensions of the measured views, the worst error, and the share of measured views with all
    three dimensions within ``within`` (default 5 %, column ``within_tol``). ``methods``: which of
    the table's methods (:func:`survey_methods`), by default the corners and the cloud on the
    stereo head's recorded pair."""
    out = []
    for key in methods:
        ok = df[f"{key}_ok"].to_numpy(bool)
        err = np.abs(df.loc[ok, [f"{key}_err{i}" for i in (1, 2, 3)]].to_numpy(float))
        out.append(
            {
                "method": key,
                "views": int(len(df)),
                "measured": int(ok.sum()),
                "success_rate": float(ok.mean()),
                "median_abs_err": float(np.median(err)) if err.size else np.nan,
                "p95_abs_err": float(np.percentile(err, 95)) if err.size else np.nan,
                "max_abs_err": float(err.max()) if err.size else np.nan,
                "within_tol": float(np.mean(err.max(axis=1) <= within)) if err.size else np.nan,
            }
        )
    return pd.DataFrame(out).set_index("method")


#: The rows of :func:`sensor_ablation`: method in the survey table -> what it measured.
ABLATION_ROWS = {
    "stereo": "stereo corners, recorded images",
    "stereo_ideal": "stereo corners, rendered images",
    "cloud": "cloud, StereoMatching depth",
    "cloud_ideal": "cloud, IdealDepth",
}


def box_sensor_ablation(survey: pd.DataFrame, within: float = 0.05) -> pd.DataFrame:
    """:func:`summarise` of the four methods of a survey with its ablation, one row per method and sensor.

    The rows (:data:`ABLATION_ROWS`) are the corners and the cloud on the pair as the stereo head
    records it (the chapter's default) and on the rendered pair (exact images and depth); the index
    is named ``method, sensor``."""
    missing = [m for m in ABLATION_ROWS if f"{m}_ok" not in survey.columns]
    if missing:
        raise ValueError(f"survey has no columns of the methods {missing}: run run_survey(..., ablation=True)")
    table = summarise(survey, within=within, methods=list(ABLATION_ROWS))
    table.index = [ABLATION_ROWS[m] for m in table.index]
    table.index.name = "method, sensor"
    return table


#: The columns of a :func:`summarise` table that are fractions (shown in per cent by :func:`percent_table`).
FRACTIONS = ("success_rate", "median_abs_err", "p95_abs_err", "max_abs_err", "within_tol")


def percent_table(summary: pd.DataFrame, decimals: int = 2) -> pd.DataFrame:
    """A :func:`summarise` table for a reader, its fractions in per cent.

    Each fraction column is multiplied by 100, rounded to ``decimals`` and renamed with a
    ``" (%)"`` suffix."""
    cols = [c for c in FRACTIONS if c in summary.columns]
    out = summary.assign(**{c: (100 * summary[c]).round(decimals) for c in cols})
    return out.rename(columns={c: c + " (%)" for c in cols})


def face_angle_deg(survey: pd.DataFrame) -> pd.Series:
    """Per view, the angle (deg, 0 to 45) in the table plane between the camera's azimuth and the box's
    nearest face normal: 0 is square on to a face, 45 midway between two."""
    return np.abs(((survey.azimuth_deg - survey.yaw_deg + 45) % 90) - 45).rename("face_angle_deg")


def success_by_angle(survey: pd.DataFrame, edges=(0, 10, 20, 30, 45), method: str = "stereo") -> pd.DataFrame:
    """The success rate of ``method`` and the number of views per bin of :func:`face_angle_deg` (``edges``, deg)."""
    ok = survey[f"{method}_ok"].astype(bool)
    out = ok.groupby(pd.cut(face_angle_deg(survey), list(edges), include_lowest=True), observed=True)
    out = out.agg(["mean", "size"]).set_axis(["success rate", "views"], axis=1)
    out.index.name = "angle to the nearest face normal (deg)"
    return out


def unchanged_by_sensor(survey: pd.DataFrame, method: str = "stereo") -> bool:
    """Whether ``method`` measured every view of a survey with its ablation exactly as ``<method>_ideal`` did:
    the same outcome, reason and dimensions (NaN matching NaN), i.e. the sensor changed none of its results."""
    cols = ["ok", "reason", "D1", "D2", "D3"]
    need = [f"{m}_{c}" for m in (method, f"{method}_ideal") for c in cols]
    missing = [c for c in need if c not in survey.columns]
    if missing:
        raise ValueError(f"survey has no columns {missing}: run run_survey(..., ablation=True)")
    a = survey[[f"{method}_{c}" for c in cols]].to_numpy(object)
    b = survey[[f"{method}_ideal_{c}" for c in cols]].to_numpy(object)
    return bool(np.all((a == b) | (pd.isna(a) & pd.isna(b))))
